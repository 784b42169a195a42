#pragma once
/// Optimisation requests and results: the JSON of `motif solve` (and of the DDS service).
///
/// Request (JSON object; unknown fields are an error; paths relative to the request file):
///   "name":       text (default: the file's stem)
///   "robot":      URDF path (default: the bundled humanoid)
///   "scene":      scene file path, or an inline scene object (model/scene.h)
///   "primitive":  primitive file path, or an inline primitive object (solver/learning/primitive.h)
///   "hand":       "left" | "right" | a body name: the effector that carries L1 (default "left";
///                 "left" means the body "left_grasp")
///   "q0":         {joint: value}: start configuration, L1 already in the hand. Without it the
///                 start comes from a preparatory reach: from the scene's q0 the controller
///                 moves the hand's grasp frame onto L1's grasp frame (2.5 s), as the paper's
///                 action sequences do before the learnt movement.
///   "attach":     {body: parent}: body-schema changes at the start (default {L1: hand});
///                 e.g. {"cup_blue": "right_grasp"} as well for the coordinated bimanual case
///   "viapoints":  K ≥ 1 (default 4), at times duration·k/K, k = 1 … K
///   "duration":   seconds (default: the primitive's duration)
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
///   "seed":       integer, recorded in the result (the solve itself is deterministic)
///
/// Result: see ResultToJson.
#include "model/collision.h"
#include "model/scene.h"
#include "solver/learning/primitive.h"
#include "solver/optim/backend.h"
#include "solver/optim/movement_problem.h"

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

namespace motif {

/// A parsed, validated request (what the JSON says, resolved to files and names).
struct MovementRequest {
  std::string name;
  std::string source;              ///< where it came from (for messages)
  std::string robot;               ///< URDF path
  Scene scene;
  learning::Primitive primitive;
  std::string hand = "left_grasp";
  bool have_q0 = false;
  std::map<std::string, double> q0;
  std::vector<std::pair<std::string, std::string>> attach;  ///< empty: {L1, hand}
  int viapoints = 4;
  double duration = 0.0;
  double dt = 0.01;
  double w_imitation = 1.0, w_collision = 1000.0, w_joint_limits = 1.0, w_final = 1.0, w_smoothness = 0.01;
  double margin = 0.06;
  double clearance = 0.02;
  std::string collision = "obstacles";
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

/// Everything built from a request: the model with the scene and body schema applied, the
/// controller with tasks and via-points, the collision model, the problem.
struct MovementSession {
  MovementRequest request;
  std::unique_ptr<Model> model;
  std::unique_ptr<LinkedObjects> links;
  std::shared_ptr<CollisionModel> collision;
  std::vector<int> clearance_pairs;        ///< pairs whose minimum distance is the clearance
  std::shared_ptr<opt::ImitationTerm> imitation;
  std::unique_ptr<opt::MovementProblem> problem;
  Eigen::VectorXd q_start;
  std::vector<std::string> components;     ///< names of the optimised task components
  double prepare_error = 0.0;              ///< residual of the preparatory reach (m), 0 with q0
};

/// Builds the session. Throws InputError for unknown bodies, joints or linked objects, a
/// preparatory reach that does not reach (naming the residual), or bad sizes.
std::unique_ptr<MovementSession> BuildSession(const MovementRequest& request);

/// Minimum distance over the session's clearance pairs along a joint trajectory (+inf if none),
/// per state and overall.
std::vector<double> ClearanceTrajectory(MovementSession& session, const Eigen::MatrixXd& Q);
double MinimumClearance(MovementSession& session, const Eigen::MatrixXd& Q);

/// Solves and returns the result JSON:
///   {"name", "status", "message", "solver", "gradient",
///    "cost": {"total", "imitation", "collision", "joint_limits", "final_target", "smoothness"},
///    "initial_cost": {... same at the primitive-mean via-points},
///    "viapoints": {"times": [K], "components": [d names], "values": [[d] × K]},
///    "trajectory": {"t": [T+1], "joints": [names], "q": [[nq] × (T+1)]},
///    "task_trajectory": {"components": [...], "x": [[d] × (T+1)], "initial_x": [...],
///                        "mean": [[d] × (T+1)], "std": [[d] × (T+1)]}  (μ_t, √diag Σ_t),
///    "clearance_trajectory": {"initial": [T+1], "optimised": [T+1]} (null: no pairs),
///    "min_clearance", "clearance", "initial_min_clearance", "joint_limit_margin",
///    "stats": {"iterations", "evaluations", "gradient_evaluations", "wall_time_s"},
///    "history": [cost per iteration], "seed"}
nlohmann::json SolveRequest(MovementSession& session);

/// The "invalid input" result for a request that could not be parsed or built.
nlohmann::json InvalidResult(const std::string& name, const std::string& message);

/// Exit status for a result: 0 converged, 1 another solver status, 2 invalid input.
int ExitStatus(const nlohmann::json& result);

}  // namespace motif
