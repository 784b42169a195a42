#pragma once
/// The paper's four experiments end to end (`motif experiment NAME`, service/cli/experiment.cc)
/// and the controller node's run (`motif control`, service/cli/control.cc), on one code path:
///
///   1. synthetic tutor demonstrations (solver/learning/tutor.h; what `motif demos` writes) →
///      DIR/demos.csv → the learnt primitive (what `motif learn` does) → DIR/primitive.json;
///   2. the movement request: the shipped request of the experiment (service/requests/) with
///      the learnt primitive, the hand, the scene and the solver of the options;
///   3. an optimisation server: a `motif serve` child process started for the run on a DDS
///      domain of 220-229 (220 + pid mod 10; stopped with SIGTERM at the end), or the existing
///      one(s) on `domain`;
///   4. with perception (`--perception`, or `--tutor-shake`) the robot first looks for
///      1 s, panning its head: the head camera and the object memory (execute.h PerceptionOptions) give the
///      object poses the controller and the optimisation request use, and the linked objects
///      are bound from the memory's saliency (`--tutor-shake OBJECT` raises OBJECT's by 1, so it
///      becomes L1 by the attention rules);
///   5. the controller executes the state chart (service/chart.h; the shipped chart of the hand,
///      or "bimanual") in Bullet, paced against the wall clock (`speed` simulated seconds per
///      second, like a robot's controller; 0: as fast as it can). When the imitation node's
///      "optimise_on_entering" node (the reach) is entered, the kinematic rollout of the
///      preparatory nodes predicts the imitation's start state and the request goes to the
///      server with that state as "q0", so the optimisation runs while the robot reaches and
///      grasps. At the imitation node: the optimised via-points if they have arrived; else the
///      primitive mean if its kinematic rollout from the predicted start keeps the request's
///      clearance and stays off every joint limit (margin > 1e-4); else the robot holds (stall_s counts it) until the answer comes, and gives
///      up (failure, the reason in the events) when no live server is left for 2 s or after
///      60 s.
///
/// Experiments: "stack" (a: stack_left), "stack-obstacle" (b: stack_obstacle), "rotate" (c:
/// rotate_box), "bimanual" (d: bimanual_stack; L1 left, L2 right: --hand must be left).
///
/// DIR/report.json (exactly these fields):
///   "experiment": name, "success": bool, "final_poses": {object: {"xyz", "quat" [w,x,y,z]}},
///   "placement_error_m", "tilt_deg" (execute.h), "min_clearance_m" (Bullet, along the executed
///   path; null: no obstacle), "imitation_error" (mean over the imitation's control steps of the
///   Mahalanobis distance √((x−μ_t)ᵀ Σ_t⁻¹ (x−μ_t)) of the executed task values; null when the
///   imitation did not run), "optimisation_time_s" (request sent → answer received, wall
///   clock; null: no answer), "stall_s" (simulated s the robot held at the imitation node
///   waiting for the optimiser), "joint_limit_margin", "events" (the chart's events in order:
///   [{"t", "type", "node", ...}], execute.h ExecuteChart; they include the prediction, the
///   request, the answer, the imitation's source and any fallback or hold with its reason, and
///   a last {"type": "outcome", "message"}), "sim_time_s", "wall_time_s".
/// Beside it: record.json (the execution record, execute.h), clearance.svg (clearance over
/// time), tube.svg (the executed task trajectory in the μ ± 2σ tube), timeline.svg (the nodes
/// over time), serve.log (the child server's stderr), demos.csv, primitive.json.
#include "service/execute.h"

#include <nlohmann/json.hpp>

#include <functional>
#include <string>

namespace motif {

struct ExperimentOptions {
  std::string name;            ///< stack, stack-obstacle, rotate, bimanual
  std::string hand = "left";   ///< left or right (not for bimanual)
  std::string scene;           ///< scene file instead of the experiment's
  std::string chart;           ///< chart file instead of the shipped one
  std::string solver;          ///< backend instead of the request's
  std::string request;         ///< a request file instead of the experiment's (no learning: its primitive)
  /// Robot description instead of the request's (`--robot`): the same primitive, learnt on the
  /// humanoid's demonstrations, run on that robot. Its scene, unless `scene` is given: the
  /// experiment's scene placed for it, model/assets/scenes/<description's "name">_<experiment
  /// name with '_' for '-'>.json (baxter_stack.json, h1_stack_obstacle.json; the description
  /// named "humanoid" keeps the experiment's own scene); none there is an InputError. Checked
  /// before anything runs (InputError naming the thing): every hand the chart grasps with is a
  /// hand of the description; perception needs its "head_camera". What the execution takes
  /// from the description (execute.cc): the hands' grasp frames and "reach" ("position_axis":
  /// the reach and the retract steer the approach axis, not the whole orientation), the IK
  /// weights and locked joints for every controller, the rest posture under the scene's q0,
  /// the head camera and the joint the look pans (the first joint above the camera that turns
  /// about a vertical axis and is neither a base joint nor locked; none: no pan). The grasp is
  /// the Bullet fixed constraint for every robot (no finger joints are closed), so a robot
  /// without fingers (H1) grasps by the constraint alone. The server started for the run
  /// serves the robot (`motif serve --robot NAME=PATH`); an existing one on `domain` must.
  std::string robot;
  bool start_server = true;    ///< start a server when domain < 0 (the controller node does not)
  std::string motif_exe;       ///< the `motif` executable for the server (empty: this process's)
  std::string out = "experiment";
  int domain = -1;             ///< ≥ 0: use the server(s) on this domain; < 0: start one
  bool yes = false;            ///< confirm critical predictions
  double speed = 1.0;          ///< simulated s per wall s (0: as fast as possible)
  bool progress = false;       ///< a progress line on a terminal
  /// Perception (execute.h PerceptionOptions; `--perception`, implied by `--tutor-shake`):
  /// object poses and the linked objects from the head camera and the object memory, not the
  /// simulator's ground truth. Off by default: with it rotate fails (see the report of issue 15).
  bool perception = false;
  std::vector<std::string> tutor_shake;  ///< objects the tutor shakes (saliency +1 each, at t = 0)
  std::vector<Perturbation> perturbations;  ///< the experimenter's pushes (execute.h)
  /// `--start-distance M`: the robot starts M metres further back from the table
  /// (service/walking.h MoveRobotBack; the chart's approach then walks, execute.h WalkOptions).
  /// A robot without a planar base out of reach at the start: a failed report (events
  /// "out_of_reach", "outcome") without starting anything.
  double start_distance = 0.0;
  int sweep = 0;               ///< > 0: RunSweep's number of scene variations
  long long seed = 1;          ///< RunSweep's seed
  /// Called for every chart event and after every control step (the controller node publishes).
  std::function<void(const nlohmann::json&)> on_event;
  std::function<void(const StepInfo&)> on_step;
};

/// The experiment names.
const std::vector<std::string>& ExperimentNames();
/// The shipped request of an experiment (service/requests/); InputError for an unknown name.
std::string ExperimentRequestPath(const std::string& name);

/// Runs one experiment and writes DIR/report.json and the files beside it; returns the
/// report. InputError for bad options (unknown experiment, hand, files; a malformed chart).
nlohmann::json RunExperiment(const ExperimentOptions& options);

/// `motif experiment NAME --sweep N --seed S --out DIR`: N seeded variations of the
/// experiment's scene, each run end to end (steps 2-4 above) with the primitive learnt once and
/// one optimisation server for the whole sweep (started for it, or the one(s) on `domain`).
/// Variation i draws from std::mt19937(S·1000003 + i) exactly as `motif bench-gen` does
/// (service/batch/generate.h, its default ranges): L1, L2 and the other objects x, y ± 0.04 m;
/// obstacles x, y ± 0.03 m, yaw ± 0.35 rad, horizontal size and height × [0.8, 1.2] each; every
/// revolute joint of the start posture (the scene's q0 over the robot description's rest
/// posture; the description's locked joints are not varied) ± 0.1 rad (clipped into its
/// limits). A draw whose objects
/// overlap or whose request cannot be built (e.g. the preparatory reach does not reach) is
/// redrawn, up to 50 times.
/// Writes DIR/run_<iii>/{scene.json, report.json}, DIR/sweep.csv (one row per run: run, seed,
/// attempts, success, placement_error_m, tilt_deg, min_clearance_m, imitation_error,
/// optimisation_time_s, stall_s, source, sim_time_s, wall_time_s, message), DIR/sweep.json (the
/// draws), DIR/sweep.svg (placement error and clearance per run) and DIR/summary.md; returns
/// the summary {"experiment", "runs", "successes", "success_fraction",
/// "median_placement_error_m" (over the runs with a measured placement),
/// "min_clearance_m" (smallest over the runs; null: no obstacle), "wall_time_s" (whole sweep),
/// "median_run_wall_time_s"}. A progress bar on a terminal only.
nlohmann::json RunSweep(const ExperimentOptions& options);
/// The summary of RunSweep as the lines printed on stdout (and in summary.md).
std::string SweepSummaryText(const nlohmann::json& summary);

}  // namespace motif
