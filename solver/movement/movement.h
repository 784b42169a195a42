#pragma once
/// The movement layer: what a movement *is*, independent of where its description came from
/// (JSON file, DDS request, a state chart). A MovementSpec is typed data (no file paths, no
/// JSON); Movement builds from it everything a solve needs and Solve returns a typed result.
///
/// A movement, in the paper's terms (§II-B, §IV, §V):
///  1. Robot and scene: a copy of the shared robot model (loaded once, read-only) with the
///     scene's objects added; the linked objects L1, L2 from the attention list (saliency).
///  2. Start state: the description's rest posture, the scene's q0 over it, then either the
///     spec's q0 (L1 already in the hand) or the preparatory reach: every carrying hand's grasp
///     frame onto its object's grasp frame (position and orientation tasks, or position and
///     the approach axis for a hand whose description says "reach": "position_axis"; one
///     via-point at kPrepareViaTime, run for kPrepareDuration), as the paper's action
///     sequences do before the learnt movement. A reach that ends more than kPrepareTolerance
///     away is an error.
///  3. Body schema: L1 attached to the hand, plus the spec's attach list (the coordinated
///     bimanual case attaches L2 to the other hand).
///  4. Tasks: the imitated ones (L1 in L2's task frame, the primitive's: position, and the polar
///     angles of L1's axis when the primitive has them; heading from the start, task_frames.h), L1 kept upright (its x, y Euler angles in the world) unless the
///     skill turns it, gaze of the description's head camera on L1 if it has one. When a hand
///     carries L2 (the coordinated bimanual case), L2 is held upright (its x, y Euler angles)
///     with its world height kCarriedLift above where it stood (task "l2_height"): the
///     relative movement alone is shared by both arms, and the share of L2's arm would push L2
///     into what it stood on. Joint limits
///     in the null space. IK metric from the description's joint weights; locked joints (the
///     description's and the spec's) get the weight kLockedWeight, so they do not move.
///  5. Via-points: K, at times duration·k/K, starting at the primitive mean μ(k/K); each may
///     move at least bounds.position (positions) or bounds.angle (angles) and at least 3σ.
///  6. Collision pairs (policy): kObstacles: pairs with an object of role obstacle or another
///     object than L1, L2 and the carried ones; kEnvironment: every robot/carried vs scene
///     pair; kAll: those plus the robot's self pairs. The description's ignored pairs are never
///     checked. The same pairs give the collision cost and
///     the clearance (min_clearance: outside the intended contacts of 8.).
///  7. Costs: imitation (μ_t, Σ_t), collision (margin), joint limits, final target (the
///     primitive's last mean, tolerance max(σ, 2 mm | 0.02 rad)), smoothness.
///  8. Usable (Solve): the result is "converged" only when the solver converged and the
///     re-check along the whole optimised trajectory holds:
///     - clearance ≥ the spec's over the clearance pairs (6.) and over the carried objects'
///       pairs with every scene object (L2, the table, the others). The contacts the task
///       intends are exempt from the clearance but may not penetrate by more than
///       kContactTolerance: a carried object with what it stands on at the start, until it
///       first gets clear of it, and L1 with what it is put down on at the end (L2 when
///       stacking, the table when placing), from the last time it is clear of it on; and every
///       carried object against the robot bodies of every other carrying hand (L1 against the
///       hand that holds L2: the bodies below the last moving joint above its grasp frame,
///       the palm and fingers);
///     - every joint within its limits (margin ≥ 0), reported per joint group naming the joint.
///     Otherwise the status is kClearance or kJointLimit and the message says which pair, when,
///     by how much. A start q0 must put each carrying hand's grasp frame at its object's grasp
///     frame (within kGraspTolerance), else InputError naming the distance.
#include "model/collision.h"
#include "model/linked_objects.h"
#include "model/scene.h"
#include "solver/learning/primitive.h"
#include "solver/movement/robot_description.h"
#include "solver/optim/backend.h"
#include "solver/optim/movement_problem.h"

#include <map>
#include <algorithm>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace motif::movement {

inline constexpr double kPrepareDuration = 2.5;   ///< s, length of the preparatory reach
inline constexpr double kPrepareViaTime = 2.0;    ///< s, time of its via-point
inline constexpr double kPrepareTolerance = 0.005;  ///< m, largest accepted residual
inline constexpr double kLockedWeight = 1e8;      ///< IK weight of a locked joint
inline constexpr double kContactTolerance = 0.005;  ///< m, penetration allowed in intended contacts
inline constexpr double kGraspTolerance = 0.01;   ///< m, hand to grasp frame at a given q0
inline constexpr double kCarriedLift = 0.03;      ///< m, a hand-carried L2 above where it stood

enum class CollisionPolicy { kObstacles, kEnvironment, kAll };
/// "obstacles", "environment", "all"; and back (InputError naming the valid ones).
const char* CollisionPolicyName(CollisionPolicy policy);
CollisionPolicy ParseCollisionPolicy(const std::string& name);

struct CostWeights {
  double imitation = 1.0;
  double collision = 1000.0;
  double joint_limits = 1.0;
  double final_target = 1.0;
  double smoothness = 0.01;
};

/// Everything that defines one movement. Defaults are those of `motif solve`.
struct MovementSpec {
  std::string name = "movement";
  std::shared_ptr<const Robot> robot;       ///< required
  Scene scene;
  learning::Primitive primitive;
  /// The hand that carries L1: a hand of the robot description ("left") or a body; empty:
  /// the description's first hand.
  std::string hand;
  /// Start configuration with L1 in the hand; nullopt: the preparatory reach.
  std::optional<std::map<std::string, double>> q0;
  /// Body-schema changes at the start (body, parent: a hand name or a body); {L1, hand} is
  /// always first, an entry for L1 replaces its parent.
  std::vector<std::pair<std::string, std::string>> attach;
  std::vector<std::string> lock;            ///< joints held still, besides the description's
  int viapoints = 4;                        ///< K ≥ 1
  double duration = 0.0;                    ///< s; 0: the primitive's duration
  double dt = 0.01;                         ///< s
  CostWeights weights;
  double margin = 0.06;                     ///< collision cost safety distance, m
  double clearance = 0.02;                  ///< clearance the result must keep, m
  CollisionPolicy collision = CollisionPolicy::kObstacles;
  double bound_position = 0.15;             ///< m
  double bound_angle = 0.5;                 ///< rad
  opt::SolverOptions solver;
  opt::GradientMode gradient = opt::GradientMode::kAdjoint;
  long long seed = 0;                       ///< recorded in the result only

  /// The effective duration: `duration`, or the primitive's when 0.
  double EffectiveDuration() const { return duration > 0 ? duration : primitive.duration; }
};

/// Limits of a spec (checked by Movement; front ends check their own input against them).
inline constexpr int kMaxViaPoints = 50;
inline constexpr double kMinDuration = 1e-3, kMaxDuration = 600.0;
inline constexpr double kMinDt = 1e-4, kMaxDt = 0.1;
inline constexpr double kMaxSteps = 100000;

/// Status of a movement result: the solver's, or what the usability re-check found.
enum class MovementStatus {
  kConverged, kIterationLimit, kTimeLimit, kFailed, kInvalidInput, kStalled, kClearance, kJointLimit
};
/// "converged", "iteration limit", "time limit", "failed", "invalid input", "stalled" (as the solver's),
/// "clearance not held", "joint limit crossed".
const char* MovementStatusName(MovementStatus status);

/// Joint-limit margin of one joint group along a trajectory: the joint closest to a limit.
struct GroupMargin {
  std::string group;
  std::string joint;   ///< the joint that sets the margin (empty: no limited joint)
  double margin = 0.0; ///< m or rad; +inf without a limited joint, negative: crossed
  double time = 0.0;   ///< s, when
};

/// The smallest distance of the re-check (clearance pairs and carried-object pairs).
struct ClearanceFinding {
  bool checked = false;    ///< false: no pair was checked at all
  std::string body_a, body_b;
  double distance = 0.0;   ///< m (+inf when not checked)
  double required = 0.0;   ///< m: the clearance, or −kContactTolerance in an intended contact
  double time = 0.0;       ///< s
  bool contact = false;    ///< in an intended contact phase
  int pairs = 0;           ///< number of pairs checked
};

/// The typed result of a solve. Trajectories hold T+1 states; K via-points; d components.
struct MovementResult {
  std::string name;
  MovementStatus status = MovementStatus::kFailed;
  opt::SolveStatus solver_status = opt::SolveStatus::kFailed;  ///< the backend's own
  std::string message;
  std::string solver;
  opt::GradientMode gradient = opt::GradientMode::kAdjoint;
  double total = 0.0, initial_total = 0.0;
  std::vector<std::pair<std::string, double>> cost, initial_cost;  ///< weighted, per term
  std::vector<double> via_times;                 ///< K, s
  std::vector<std::string> components;           ///< d names
  std::string task_frame;                        ///< "L2 (axial, heading 1.57 rad)", task_space.h
  Eigen::MatrixXd viapoints;                     ///< d × K
  Eigen::VectorXd time;                          ///< T+1
  std::vector<std::string> joints;               ///< nq
  Eigen::MatrixXd q;                             ///< nq × (T+1)
  Eigen::MatrixXd x, initial_x, mean, stddev;    ///< d × (T+1): task values, μ_t, √diag Σ_t
  bool has_clearance_pairs = false;
  std::vector<double> clearance_initial, clearance_optimised;  ///< T+1 each (+inf: no pairs)
  double min_clearance = 0.0, initial_min_clearance = 0.0;     ///< +inf without pairs
  double clearance = 0.0, margin = 0.0;          ///< the spec's
  double joint_limit_margin = 0.0;               ///< smallest distance to a limit (negative: crossed)
  std::vector<GroupMargin> joint_limit_margins;  ///< per joint group
  ClearanceFinding worst;                        ///< the re-check's worst margin to its requirement
  int iterations = 0, evaluations = 0, gradient_evaluations = 0;
  double wall_time_s = 0.0;
  std::vector<double> history;
  double prepare_error = 0.0;                    ///< m, 0 with q0
  int steps = 0;
  double dt = 0.0;
  int scaled_steps = 0, saturated_steps = 0, clamped_steps = 0;
  long long seed = 0;
};

class Movement {
 public:
  /// Builds the movement. Throws InputError for unknown bodies, joints or hands, no salient
  /// L1 (or L2 when the primitive needs one), a preparatory reach that does not reach (naming
  /// the residual), out-of-range values or bad sizes.
  explicit Movement(MovementSpec spec);
  ~Movement();
  Movement(const Movement&) = delete;
  Movement& operator=(const Movement&) = delete;

  const MovementSpec& spec() const { return spec_; }
  const Model& model() const { return *model_; }
  /// The movement's own model (scene added, body schema at the start); changing its structure
  /// invalidates the controller and collision model built on it.
  Model& mutable_model() { return *model_; }
  const LinkedObjects& links() const { return *links_; }
  std::shared_ptr<const LinkedObjects> shared_links() const { return links_; }
  std::shared_ptr<const CollisionModel> shared_collision_model() const { return collision_; }
  const CollisionModel& collision_model() const { return *collision_; }
  opt::MovementProblem& problem() { return *problem_; }
  const opt::ImitationTerm& imitation() const { return *imitation_; }
  const Eigen::VectorXd& q_start() const { return q_start_; }
  /// Pairs whose minimum distance is the clearance (indices into collision_model().pairs()).
  const std::vector<int>& clearance_pairs() const { return clearance_pairs_; }
  const std::vector<std::string>& components() const { return components_; }
  double prepare_error() const { return prepare_error_; }
  /// Bodies of L1 and L2 (0: world) and of the carrying hand.
  int l1() const { return l1_; }
  int l2() const { return l2_; }
  int hand() const { return hand_; }
  /// Body-schema changes applied at the start: (body, new parent), {L1, hand} first.
  const std::vector<std::pair<int, int>>& attach() const { return attach_; }
  /// Heading of L2's task frame fixed at the start (rad; 0 for a full frame), task_frames.h.
  double heading() const { return heading_; }

  /// Minimum distance over the clearance pairs per state of Q (+inf without pairs; intended
  /// contacts, 8., left out), and overall.
  std::vector<double> ClearanceTrajectory(const Eigen::MatrixXd& Q) const;
  double MinimumClearance(const Eigen::MatrixXd& Q) const;

  /// Optimises the via-points from the primitive mean and evaluates the result (re-checked).
  MovementResult Solve();
  /// Cuts the solver's time limit for the next Solve to at most `seconds` (> 0), e.g. to meet a
  /// server's deadline measured after the movement was built.
  void LimitSolveTime(double seconds) {
    spec_.solver.time_limit = spec_.solver.time_limit > 0 ? std::min(spec_.solver.time_limit, seconds) : seconds;
  }
  /// The re-check of a joint trajectory (8.): the finding whose distance falls furthest below
  /// its requirement (or, if none does, the smallest clearance), and per-group limit margins.
  ClearanceFinding CheckClearance(const Eigen::MatrixXd& Q) const;
  std::vector<GroupMargin> JointLimitMargins(const Eigen::MatrixXd& Q) const;

 private:
  void PairDistances(const std::vector<int>& pairs, const Eigen::MatrixXd& Q, Eigen::MatrixXd& d,
                     Eigen::MatrixXd& required) const;

  MovementSpec spec_;
  std::unique_ptr<Model> model_;
  std::shared_ptr<LinkedObjects> links_;
  std::shared_ptr<CollisionModel> collision_;
  std::vector<int> clearance_pairs_;
  std::vector<int> carried_pairs_;   // carried object vs scene objects (check only)
  std::vector<int> carried_;         // carried object bodies
  std::vector<std::pair<int, int>> attach_;
  std::shared_ptr<opt::ImitationTerm> imitation_;
  std::unique_ptr<opt::MovementProblem> problem_;
  Eigen::VectorXd q_start_;
  std::vector<std::string> components_;
  double prepare_error_ = 0.0;
  int l1_ = 0, l2_ = 0, hand_ = 0;
  double heading_ = 0.0;
};

}  // namespace motif::movement
