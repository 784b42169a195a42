#pragma once
/// Executing a movement request in the simulated world, in closed loop (`motif execute`).
///
/// Sequence (the paper's action sequence around one learnt primitive), run as a state chart
/// (service/chart.h; the shipped service/charts/left.json, right.json, bimanual.json): each
/// step below is a node's primitive, events decide the transitions:
///   1. start: the scene's q0, objects where the scene puts them, grippers open;
///   2. preparatory reach (reach_duration; via-points at 0.35, 0.7 and 1 × reach_time): every
///      carrying hand's grasp frame straight up to lift_height above the grasp height, then to
///      the pre-grasp (pregrasp_distance back along the approach axis, pregrasp_lift up), then
///      onto its object's grasp frame (position and orientation in the world); the targets are
///      re-read from the simulated object every control step;
///   3. grasp: body schema Attach(object, hand) and Bullet's fixed constraint at the same
///      instant (sim/world.h), at the measured relative pose;
///   4. the optimised movement: the request's tasks (L1 in L2, its axis or upright, gaze) with
///      the given via-points, for the request's duration plus hold_time; when a hand holds L2,
///      one task more holds L2's height l2_lift above where it was grasped;
///   4b. place (when a hand holds L2, as in the paper's bimanual experiment): L2 goes back
///      upright to where it was picked up (place_lift above it at 0.5 × place_duration, then
///      place_height above it at 0.85 ×), L1 kept where it is relative to L2;
///   5. release: Detach under the world and remove the constraint (every grasped object);
///   6. retract: every hand retract_distance back along its approach axis and retract_lift up;
///   7. settle (settle_time) with the servos holding, then the outcome is measured.
/// The controller (attractor + IK, joint-limit avoidance in the null space; collision
/// avoidance in the null space with the request's obstacle pairs and margin) steps every
/// control_dt (default 10 ms, 100 Hz) from the joint state measured in Bullet
/// (Controller::Step(q, q̇, dt), solver/controller.h: a joint that overshot a limit slightly is
/// clamped and counted); its command (q, q̇) is the servo target (sim/world.h) while the
/// physics steps at 1 kHz in between. Each phase's controller starts (Reset) from the measured
/// q and q̇. Every control step the poses of the objects not held by the robot are
/// read back into the model, so tasks on L1/L2 follow an object that moves.
///
/// Contacts between the palm and fingers of a hand and the object that hand grasps are off in
/// physics for the whole execution (the grasp is the fixed constraint; see sim/world.h).
///
/// Outcome JSON (ExecuteRequest):
///   "name", "success" (bool), "status": "success" | "failed" | "invalid input", "message",
///   "solve": {"source": "solved" | "result" | "primitive mean", "status", "wall_time_s"},
///   "final_object_poses": {name: {"xyz": [3], "quat": [w, x, y, z]}},
///   "placement_error_m": |L1 in L2 after settling − the primitive's final mean| (position rows),
///   "tilt_deg": stack (no polar task): angle between L1's and L2's z axes; rotate (polar):
///               angle between L1's axis in L2 and the primitive's final direction,
///   "min_clearance_m": smallest Bullet distance between the robot or a carried object and the
///               request's obstacles (role "obstacle" and the objects other than L1, L2 and the
///               carried ones) over every control step (null: no obstacles),
///   "unplanned_contacts": [{"t", "what": "contact" | "knocked_over", "a", "b"}]: robot or
///               carried object touching an obstacle; an object other than L1 and the carried
///               ones moved by more than knocked_distance or tilted by more than knocked_tilt_deg,
///   "controller": {"steps", "clamped_steps" (steps whose measured state had a joint outside its
///               limits, clamped by the controller), "max_limit_violation" (rad or m)},
///   "max_tracking_error_rad": largest |commanded − measured| joint value one control step
///               after the command (rad or m; grippers excluded),
///   "joint_limit_margin": smallest distance of a measured joint to its limit (rad or m; joints
///               held by the execution rather than the controller excluded),
///   "reach_error_m": grasp-frame position error at the end of the reach,
///   "sim_time_s", "wall_time_s", "real_time_factor" (sim / wall, execution only),
///   "cpu_time_s", "cpu_real_time_factor" (the executing thread's CPU time, and sim / CPU: the
///               figure without the waiting for a loaded machine's cores),
///   "control_rate_hz", "physics_rate_hz", "phases": [{"name", "start", "end"}],
///   "thresholds": {"placement_m", "tilt_deg"}.
/// Success: placement ≤ 1 cm, tilt ≤ 5°, no unplanned contact, reach error ≤ 1 cm.
///
/// Record (ExecuteRequest with a record pointer; `motif execute --record FILE`), one JSON object:
///   {"format": "motif-execution-record", "version": 1, "name", "request" (the request file),
///    "joints": [nq names], "objects": [names],
///    "control_dt": s, "physics_dt": s,
///    "frames": [{"t": s, "phase": name, "q": [nq measured], "q_cmd": [nq commanded],
///                "objects": [[x, y, z, qw, qx, qy, qz] per object, world frame],
///                "clearance": m or null, "placement": m (L1 in L2 vs the primitive's final mean)}],
///    "events": [{"t", "type": "begin" | "end", "a", "b", "kind"}       contacts (sim/world.h)
///               {"t", "type": "grasp" | "release", "object", "hand"}],
///    "phases": [{"name", "start", "end"}], "outcome": {... as above}}
/// Frames are written every control step; poses in metres and unit quaternions.
#include "model/object_memory.h"
#include "service/chart.h"
#include "service/movement_request.h"
#include "sim/perception.h"
#include "sim/world.h"

#include <nlohmann/json.hpp>

#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

namespace motif {

/// An experimenter's push: at `time` (s from the start), `object` is moved by `offset` (world, m).
struct Perturbation {
  double time = 0.0;
  std::string object;
  Vec3 offset = Vec3::Zero();
};

/// An experimenter's occlusion (tests of perception): from `from` to `to` (s) `object` is held in
/// the air (re-placed every control step) with the centre of its first collision shape at 60 %
/// of the way from the camera body to the middle of `target` (4 cm above its frame); at `to` it goes back where it was at `from`.
struct Occlusion {
  std::string object, target;
  double from = 0.0, to = 0.0;
};

/// Perception (issue 15; off by default, on in `motif experiment`). When enabled the controller
/// does not read the objects' poses from the simulator: a sim::HeadCamera on `camera_body`
/// observes the Bullet world (sim/perception.h; field of view, ray-test occlusion, seeded noise,
/// its rate) and an ObjectMemory (model/object_memory.h) keeps the estimates. Every control
/// step: the memory advances, takes the camera's observations, and takes the pose of every
/// object the robot holds from the body schema (ObjectMemory::Carry: the model's forward
/// kinematics at the measured joints); the estimates of the other known objects are written
/// into the model (ObjectMemory::WriteTo; an object standing in the world by the estimate's
/// position and heading only: objects stand upright on the table, and the estimate's tilt noise
/// would otherwise enter the body schema at a grasp; the table itself, role "table", is
/// furniture known from the scene, not perceived), which the tasks, the reach targets, the prediction
/// and the request to the optimiser (ChartHooks::on_request's `perceived` request: scene
/// object poses = the estimates' positions and headings) use. Before the chart starts the robot
/// stands for `look_time`, looking, its head panning once to each side and back; the tutor's shakes (`excite`: object, saliency added,
/// at t = 0) raise an object's event saliency; then the linked objects are bound from the
/// memory's saliency by the attention rules (LinkedObjects(2, 0.1, 0.05), as the movement
/// layer's): if that differs from the request's binding, ExecuteChart rebinds the request (its
/// scene saliency := the memory's) and runs it. Physics and the outcome's measurements
/// (placement, tilt, clearance, reach error) stay ground truth.
/// Outcome: "perception": {"camera", "linked": [L1, L2 names], "excited": [..], "look_time_s",
/// "objects": {name: {"observations", "confidence" (final), "min_confidence" (smallest after the
/// first observation), "lost" (ever below lost_confidence after being seen), "estimate_error_m"
/// (final |estimate − truth|)}}, "timeline": {"t": [..], name: [confidence ..]} (10 Hz)}.
struct PerceptionOptions {
  bool enabled = false;
  std::string camera_body = "head_camera";
  sim::CameraOptions camera;
  ObjectMemoryOptions memory;
  double look_time = 1.0;  ///< s
  /// During the look the robot pans this joint (if the robot has it; empty: none) once to each
  /// side and back: scan_amplitude · sin(2π t / look_time) about its start value (rad).
  std::string scan_joint = "head_pan";
  double scan_amplitude = 0.6;
  std::vector<std::pair<std::string, double>> excite;
};

/// Walking (issue 15; service/walking.h). Before the chart starts (after the look, with
/// perception) a whole-body reach probe from the start posture with the base held tells whether
/// L1 and L2 are within reach: L1 of the hand that grasps it, L2 of the hand that grasps it or
/// else of L1's hand (L1 goes onto it). When one is not, and the robot description has a planar
/// base, the chart's first reach node (the approach) walks first: its base joints go to the
/// stance in front of the linked objects (PlanStance: their middle `standoff` ahead), in the
/// whole-body IK (task "base"; the arms keep their posture), then the node reaches from where it
/// stands, the reach nodes holding the base there; its timeouts count from the walk's end. While the base moves, the object
/// memory (perception) is frozen in world coordinates (ObjectMemory::Freeze). The prediction of
/// the imitation's start state (ChartHooks::on_request) includes the walk. A robot without a
/// planar base does not walk: an object out of reach at the start aborts the run before it moves,
/// naming the object, the hand, the distance left and why the robot cannot walk. Otherwise (no
/// walk; and in the nodes after the reach) the base joints are what they were: joints of the
/// whole-body IK like the others.
/// Outcome: "walk": null (in reach) or {"from": [x, y, yaw], "to": [x, y, yaw] (planned stance),
/// "reached": [x, y, yaw] (measured at the walk's end), "distance_m" (planned), "walked_m"
/// (measured straight-line distance of the base), "turn_rad", "planned_time_s", "start_s",
/// "end_s", "probes": [{"object", "hand", "error_m", "in_reach"}]}; events "walk_started" and
/// "walk_ended" (node, distances, times) and, for a robot that cannot walk, "out_of_reach".
struct WalkOptions {
  bool enabled = true;
  double standoff = 0.44;       ///< m from the linked objects' middle
  double speed = 0.25;          ///< m/s, average along the minimum-jerk path
  double turn_rate = 0.5;       ///< rad/s, average
  double settle = 0.5;          ///< s at the stance before the reach
  double reach_tolerance = 0.02;  ///< m: the probe's distance left beyond which an object is out of reach
};

/// Gaze (issue 15; solver/gaze_cost.h): where the robot description has a head camera, the
/// head keeps the most salient object in view during the movements: a GazeCost in the null
/// space of every node's controller (walk, reach, place, retract; the imitation has the
/// movement's own gaze task on L1, movement.h 4.), moving only the head's joints, so the hands'
/// tasks are not disturbed. The target: with perception, the most salient object the memory
/// knows; otherwise L1. Outcome: "gaze": {"camera", "head_joints", "target" (last), "steps"
/// (control steps of the chart), "l1_in_view_steps", "l1_in_view_fraction" (L1's centre, ground
/// truth, within the camera's field of view, PerceptionOptions::camera's angles)}; null without
/// a head camera.
struct GazeOptions {
  bool enabled = true;
  double weight = 5.0;       ///< GazeCost weight (1/s)
  double saturation = 0.2;   ///< rad
};

struct ExecuteOptions {
  double control_dt = 0.01;          ///< s, ≥ 1 ms, a multiple of the physics step, ≤ 10 ms
  sim::WorldOptions world;
  double reach_time = 2.3, reach_duration = 2.8;  ///< s: grasp via-point, end of the reach
  double lift_height = 0.10;         ///< m above the grasp frame: first reach via-point
  double pregrasp_distance = 0.12;   ///< m back along the approach axis: second via-point
  double pregrasp_lift = 0.03;       ///< m up at the pre-grasp
  double hold_time = 0.5;            ///< after the movement's duration, before release
  /// A hand holding L2 (coordinated bimanual) keeps it this far above where it was grasped during
  /// the movement (m; negative: no such task), step 4.
  double l2_lift = 0.03;
  /// Putting down an L2 held by a hand (step 4b): phase length, height above its place of the
  /// first via-point, height above its place of the last one (s, m, m).
  double place_duration = 2.0, place_lift = 0.05, place_height = 0.002;
  double retract_distance = 0.10, retract_lift = 0.05, retract_duration = 1.0;
  double settle_time = 1.0;
  double placement_tolerance = 0.01; ///< m
  double tilt_tolerance_deg = 5.0;
  double reach_tolerance = 0.01;     ///< m
  double knocked_distance = 0.02;    ///< m
  double knocked_tilt_deg = 10.0;
  bool null_space_collision = true;  ///< collision avoidance in the controller's null space
  std::vector<Perturbation> perturbations;
  /// A critical prediction (unreachable grasp, joint limit crossed in the kinematic rollout of
  /// the preparatory nodes) is confirmed automatically (`--yes`); otherwise the run holds and
  /// ends failed, saying why.
  bool confirm_critical = true;
  double max_sim_time = 120.0;       ///< s: a chart that has not ended by then is aborted
  PerceptionOptions perception;
  std::vector<Occlusion> occlusions;
  WalkOptions walk;
  GazeOptions gaze;
};

/// What the imitation node does when it starts, and every control step while it holds.
struct ImitationChoice {
  enum class Kind { kExecute, kHold, kAbort } kind = Kind::kExecute;
  Eigen::MatrixXd via_points;        ///< kExecute: d × K
  std::string source;                ///< kExecute: "optimised", "primitive mean", "given"
  std::string why;                   ///< kHold / kAbort: the reason (published as an event)
};

/// The controller's state after one control step (for publishing and pacing).
struct StepInfo {
  double t = 0.0;
  const Eigen::VectorXd* q = nullptr;
  const Eigen::VectorXd* qdot = nullptr;
  std::string node;                  ///< active leaf
  const sim::World* world = nullptr;
  const Model* model = nullptr;
};

/// Callbacks of a chart execution (all optional).
struct ChartHooks {
  /// The imitation node's request is due (its "optimise_on_entering" node was entered):
  /// `q_predicted` is the start state predicted by the kinematic rollout of the preparatory
  /// nodes; `perceived` the request as the controller knows the scene (with perception: the
  /// object memory's estimates and binding; otherwise the request itself). The returned JSON
  /// is merged into the prediction event.
  std::function<nlohmann::json(const MovementRequest& perceived, const Eigen::VectorXd& q_predicted, double t)> on_request;
  /// The imitation node's choice (default: execute the via-points given to ExecuteChart).
  std::function<ImitationChoice(double t)> imitation;
  /// True once the optimised answer has arrived (fires the "answer" event once).
  std::function<bool()> answer_ready;
  std::function<void(const nlohmann::json& event)> on_event;
  std::function<void(const StepInfo&)> on_step;
};

/// Via-points (d × K, the session's components × via-points) from a result JSON's
/// "viapoints"; InputError if components or count do not match the request.
Eigen::MatrixXd ViaPointsFromResult(const MovementSession& session, const nlohmann::json& result);
/// The primitive-mean via-points of a request (what the optimiser starts from).
Eigen::MatrixXd MeanViaPoints(const MovementSession& session);

/// Executes the request with the given via-points (d × K) by its default chart
/// (DefaultChartName) and returns the outcome JSON (header comment). Builds its own session from the request. If `record` is not null it
/// receives the record. InputError on bad via-points or options; a failed execution is an
/// outcome with "success": false, never an exception.
nlohmann::json ExecuteRequest(const MovementRequest& request, const Eigen::MatrixXd& via_points,
                              const ExecuteOptions& options = {}, nlohmann::json* record = nullptr);

/// Executes the request by the state chart (service/chart.h): nodes are the phases above
/// (reach = 2, grasp = 3, imitate = 4, place = 4b, release = 5, retract = 6, hold = 7), events
/// decide the transitions. The outcome has the fields above ("phases": the chart's leaves
/// with a duration) plus "chart" (its name), "final_node", "chart_events" ([{"t", "type":
/// "entered" | "target_reached" | "timeout" | "grasp_closed" | "released" | "contact_begun" |
/// "contact_ended" | "prediction" | "confirmation" | "answer" | "holding" | "imitation" |
/// "abort", "node", ...}] in order), "stall_s" (s the robot held at the imitation node waiting),
/// "imitation": {"source", "t": [s from the movement's start], "x": [[d]], "mean": [[d]],
/// "std": [[d]], "mahalanobis": [..], "error": mean of the Mahalanobis distances
/// √((x−μ_t)ᵀ Σ_t⁻¹ (x−μ_t)), task values at the measured state every control step, μ_t and
/// Σ_t of the primitive at the normalised time}. InputError when the chart does not fit the
/// request (its hands against the request's hand and attach list).
nlohmann::json ExecuteChart(const MovementRequest& request, const StateChart& chart, const Eigen::MatrixXd& via_points,
                            const ExecuteOptions& options = {}, const ChartHooks& hooks = {},
                            nlohmann::json* record = nullptr);
/// The shipped chart a request runs by default: "bimanual" when it attaches L2 to a hand, else
/// the request's hand ("left" when empty).
std::string DefaultChartName(const MovementRequest& request);

/// Exit status of an outcome: 0 success, 1 failed, 2 invalid input.
int ExecuteExitStatus(const nlohmann::json& outcome);

}  // namespace motif
