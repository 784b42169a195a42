#pragma once
/// Optimisation requests and results: the JSON of `motif solve` (and of the DDS service).
///
/// service/ only translates: JSON → MovementRequest (this file) → movement::MovementSpec
/// (solver/movement/movement.h, which decides what the movement is) and
/// movement::MovementResult → JSON. Another front end (DDS) fills a MovementRequest, or a
/// MovementSpec directly.
///
/// Request (JSON object; unknown fields are an error; paths relative to the request file):
///   "name":       text (default: the file's stem)
///   "robot":      robot description (.json, solver/movement/robot_description.h) or a bare URDF
///                 (default: the bundled humanoid's description, model/assets/robots/humanoid.json)
///   "scene":      scene file path, or an inline scene object (model/scene.h)
///   "primitive":  primitive file path, or an inline primitive object (solver/learning/primitive.h)
///   "hand":       a hand of the robot description ("left", "right" for the humanoid) or a body
///                 name: the effector that carries L1 (default: the description's first hand)
///   "q0":         {joint: value}: start configuration, L1 already in the hand. Without it the
///                 start comes from a preparatory reach: from the scene's q0 the controller
///                 moves the hand's grasp frame onto L1's grasp frame (2.5 s), as the paper's
///                 action sequences do before the learnt movement.
///   "attach":     {body: parent}: body-schema changes at the start (default {L1: hand}); the
///                 parent is a hand name or a body, e.g. {"cup_blue": "right"} as well for the
///                 coordinated bimanual case
///   "lock":       [joint, …]: joints held still during the movement (besides the description's)
///   "viapoints":  K ≥ 1 (default 4), at times duration·k/K, k = 1 … K
///   "duration":   seconds (default: the primitive's duration); the effective value must be in
///                 [0.001, 600] s and give at least one step of dt
///   "dt":         seconds (default 0.01)
///   "weights":    {"imitation", "collision", "joint_limits", "final_target", "smoothness"}
///                 (defaults 1, 1000, 1, 1, 0.01; 0 switches a term off)
///   "margin":     collision cost safety distance, m (default 0.06): pairs closer than this cost
///   "clearance":  clearance the result must keep, m (default 0.02): reported and checked
///   "collision":  "obstacles" (default: pairs with an object of role "obstacle" or another
///                 object than L1, L2 and the carried ones — distractors, a tray's cups) |
///                 "environment" (every robot/carried-object vs scene pair) | "all" (plus self pairs)
///   "bounds":     {"position": m, "angle": rad}: via-points may move at least this far from the
///                 primitive mean (default 0.15 m, 0.5 rad; at least 3σ)
///   "solver":     {"name": backend (default "ipopt"), "max_iterations" (default 100),
///                  "time_limit" s (default 30), "tolerance" (default 1e-6),
///                  "gradient": "adjoint" (default) | "finite-difference", "options": {…}: options of
///                  the named backend, dropped when another backend is chosen (--solver)}
///   "seed":       integer in [−2^63, 2^63 − 1], recorded in the result (the solve is deterministic)
/// Integers out of their range (also beyond 64 bits) are errors, never narrowed.
///
/// Result: see ResultToJson.
#include "model/scene.h"
#include "solver/learning/primitive.h"
#include "solver/movement/movement.h"
#include "solver/optim/backend.h"
#include "solver/optim/movement_problem.h"

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

namespace motif {

/// A parsed, validated request (what the JSON says, resolved to files and names). Field
/// meanings and defaults as in the JSON above; ToSpec turns it into the movement layer's spec.
struct MovementRequest {
  std::string name;
  std::string source;              ///< where it came from (for messages)
  std::string robot;               ///< robot description (.json) or URDF path; empty: the bundled humanoid
  Scene scene;
  learning::Primitive primitive;
  std::string hand;                ///< hand name of the description or body; empty: its first hand
  bool have_q0 = false;
  std::map<std::string, double> q0;
  std::vector<std::pair<std::string, std::string>> attach;  ///< (body, parent); {L1, hand} implied
  std::vector<std::string> lock;   ///< joints held still
  int viapoints = 4;
  double duration = 0.0;           ///< s; 0: the primitive's
  double dt = 0.01;
  double w_imitation = 1.0, w_collision = 1000.0, w_joint_limits = 1.0, w_final = 1.0, w_smoothness = 0.01;
  double margin = 0.06;
  double clearance = 0.02;
  movement::CollisionPolicy collision = movement::CollisionPolicy::kObstacles;
  double bound_position = 0.15, bound_angle = 0.5;
  opt::SolverOptions solver;
  opt::GradientMode gradient = opt::GradientMode::kAdjoint;
  long long seed = 0;
};

/// Parses a request; `base_dir` resolves relative paths. Throws InputError naming the field
/// (e.g. `request.json: "weights": "collision": expected a number >= 0, got "high"`).
MovementRequest ParseRequest(const nlohmann::json& j, const std::string& source, const std::string& base_dir);
MovementRequest LoadRequest(const std::string& path);

/// Switches the request to backend `name` (or alias; InputError if unknown). The request's
/// backend options belong to the backend it named, so they are dropped on a switch.
void UseBackend(MovementRequest& request, const std::string& name);

/// The robot of a request path (description or URDF; empty: the bundled humanoid), loaded once
/// per process and shared read-only by every movement built on it (thread-safe).
std::shared_ptr<const movement::Robot> SharedRobot(const std::string& path);

/// The movement layer's spec of a request (loads the robot through SharedRobot).
movement::MovementSpec ToSpec(const MovementRequest& request);

/// A request and the movement built from it; the other members are views into the movement
/// (kept for the front ends written against the session before the movement layer existed).
struct MovementSession {
  MovementRequest request;
  std::unique_ptr<movement::Movement> movement;
  opt::MovementProblem* problem = nullptr;  ///< &movement->problem()
  Model* model = nullptr;                   ///< &movement->mutable_model()
  std::shared_ptr<const LinkedObjects> links;
  std::shared_ptr<const CollisionModel> collision;
  std::vector<int> clearance_pairs;         ///< pairs whose minimum distance is the clearance
  Eigen::VectorXd q_start;
  std::vector<std::string> components;      ///< names of the optimised task components
  double prepare_error = 0.0;               ///< residual of the preparatory reach (m), 0 with q0
  int hand = 0;                             ///< body carrying L1
  std::vector<std::pair<int, int>> attach;  ///< (body, parent) at the start, {L1, hand} first
};

/// Builds the session. Throws InputError for unknown bodies, joints or linked objects, a
/// preparatory reach that does not reach (naming the residual), or bad sizes.
std::unique_ptr<MovementSession> BuildSession(const MovementRequest& request);

/// Minimum distance over the session's clearance pairs along a joint trajectory (+inf if none),
/// per state and overall.
std::vector<double> ClearanceTrajectory(MovementSession& session, const Eigen::MatrixXd& Q);
double MinimumClearance(MovementSession& session, const Eigen::MatrixXd& Q);

/// The JSON of a typed result (the fields listed at SolveRequest).
nlohmann::json ResultToJson(const movement::MovementResult& result);

/// Solves and returns the result JSON:
///   {"name", "status", "message", "solver", "gradient",
///    "cost": {"total", "imitation", "collision", "joint_limits", "final_target", "smoothness"},
///    "initial_cost": {... same at the primitive-mean via-points},
///    "viapoints": {"times": [K], "components": [d names], "values": [[d] × K]},
///    "trajectory": {"t": [T+1], "joints": [names], "q": [[nq] × (T+1)]},
///    "task_trajectory": {"components": [...], "frame": "L2 (axial, heading δ rad)" (task_space.h),
///                        "x": [[d] × (T+1)], "initial_x": [...],
///                        "mean": [[d] × (T+1)], "std": [[d] × (T+1)]}  (μ_t, √diag Σ_t),
///    "clearance_trajectory": {"initial": [T+1], "optimised": [T+1]} (null: no pairs),
///    "min_clearance" (m, or "no pair checked"), "clearance", "initial_min_clearance",
///    "check": {"pairs", "body_a", "body_b", "distance", "required", "time", "intended_contact",
///              "held"} — the re-check's tightest pair (movement.h, 8.), or "no pair checked",
///    "joint_limit_margin", "joint_limit_margins": {group: {"joint", "margin", "time"}},
///    "status": "converged" only if the solver converged and the re-check held; else the
///              solver's status, or "clearance not held" / "joint limit crossed" (message: which
///              pair or joint, when, by how much); "solver_status": the backend's own,
///    "stats": {"iterations", "evaluations", "gradient_evaluations", "wall_time_s"},
///    "history": [cost per iteration], "seed"}
nlohmann::json SolveRequest(MovementSession& session);

/// The "invalid input" result for a request that could not be parsed or built.
nlohmann::json InvalidResult(const std::string& name, const std::string& message);

/// Exit status for a result: 0 converged, 1 another solver status, 2 invalid input.
int ExitStatus(const nlohmann::json& result);

}  // namespace motif
