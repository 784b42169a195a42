#pragma once
/// The whole-body controller: active task descriptors, a sequential attractor per task
/// dimension, and the IK step of eq. (4) with null-space secondary costs.
///
/// One Step(dt) from the state (q_t, q̇_t):
///   1. the attractor advances its reference: r_{t+1} from r_t and the active via-point
///      (attractor.h);
///   2. forward kinematics at q_t; the stacked task values x_t, Jacobian J_t (m × nq) and
///      feedback e_t = K Δe(r_{t+1}, x_t), each task's own Error (tasks.h);
///   3. the secondary costs' sum H(q_t) and gradient ∂H/∂q;
///   4. the IK step δq_t with limits (ik.h); q_{t+1} = q_t + δq_t, q̇_{t+1} = δq_t / Δt.
/// Deterministic (no randomness, no threads) and free of heap allocation after the first Step
/// with a given task set (tested by counting operator new).
///
/// Task sets: SetTasks replaces the active tasks (entering a new node of a movement sequence)
/// and starts their reference at the descriptors' current values with velocity J q̇, so the
/// commanded joints do not jump. Via-points live in the stacked task space (task i occupies
/// rows task_offset(i) … + dim); MakeViaPoint builds one from per-task targets by name, leaving
/// the other tasks unspecified (they keep their current value).
///
/// Closed loop (executing on a robot or in a simulation), once per control period:
///
///     const StepReport& r = c.Step(q_measured, qdot_measured, dt);   // q command in c.q()
///     if (r.clamped_joints > 0) ...      // the robot overshot a limit slightly (counted)
///     if (c.Reached(0.005)) ...          // the final targets are met: next node
///     if (links.Update(model)) c.SetLinkedObjects(&links);   // attention changed: re-bind
///
/// A measured joint at most ControllerOptions::limit_tolerance outside its limits (a servo
/// overshoots) is clamped into them and reported in the StepReport and counters(), never
/// thrown; farther outside, or not finite, it is bad input (InputError naming the joint).
///
/// Ownership (Model / Data, as in Pinocchio):
///  - The Model is held read-only: constructed from a shared_ptr, the controller shares that
///    Model (loaded once for many movements); from a `const Model&` it refers to it (the
///    caller keeps it alive). The controller never edits it. Edits the owner makes to a
///    referred Model are seen by the next step (the execution layer moves perceived objects
///    that way); body-schema changes go through the controller (below), after which the
///    controller has its own Model and no longer sees the owner's.
///  - The body schema is the controller's own: Attach / Detach / ChangeBodySchema give the
///    controller a new Model (copy-on-write) with the body re-hung, and update together its
///    Data, the collision pairs of its secondary costs and its linked objects. The Model it
///    shared before is never modified, so other controllers and clones are not affected.
///  - Everything a step writes (kinematics Data, task scratch, IK workspace, attractor state,
///    linked-object table, the secondary costs' own buffers) belongs to this controller.
///    Tasks are immutable and shared between controllers.
///  - Clone() gives an independent controller in the same state (same Model and tasks shared,
///    secondary costs cloned, everything else copied): two clones step in two threads with
///    results bit-identical to stepping them one after the other (tested).
#include "model/body_schema.h"
#include "model/linked_objects.h"
#include "model/tasks.h"
#include "solver/attractor.h"
#include "solver/ik.h"
#include "solver/secondary_cost.h"

#include <array>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace motif {

struct ControllerOptions {
  IkOptions ik;
  double feedback_gain = 1.0;  ///< K ∈ (0, 1]: fraction of the task error corrected per step
  /// How far [rad or m] a measured joint (Step, Reset) may lie outside its position limits
  /// and still be clamped into them and reported, instead of rejected with InputError.
  double limit_tolerance = 0.05;
};

/// What the last Step (or Reset) did with the state it was given.
struct StepReport {
  int clamped_joints = 0;      ///< measured joints outside their limits, clamped into them
  double max_violation = 0.0;  ///< largest distance of a measured joint outside its limits
  int worst_joint = -1;        ///< the joint of max_violation (−1: none outside)
};

/// Totals since construction (Clone copies them).
struct ControllerCounters {
  long steps = 0;              ///< Step calls
  long clamped_steps = 0;      ///< steps (and resets) whose measured state was clamped
  long clamped_joints = 0;     ///< sum of StepReport::clamped_joints
  double max_violation = 0.0;  ///< largest StepReport::max_violation
  long rebinds = 0;            ///< tasks re-initialised because their linked objects re-bound
  long body_schema_changes = 0;
};

class Controller {
 public:
  /// The controller starts at the neutral configuration with no tasks. Throws InputError for
  /// bad options. The first form refers to `model` (not owned: it must outlive the
  /// controller); the second shares it (null throws InputError).
  explicit Controller(const Model& model, const ControllerOptions& options = {});
  explicit Controller(std::shared_ptr<const Model> model, const ControllerOptions& options = {});

  Controller(Controller&&) noexcept = default;
  Controller& operator=(Controller&&) noexcept = default;
  /// An independent copy in the same state (see the header): same Model and tasks, secondary
  /// costs cloned (SecondaryCost::Clone), all buffers its own.
  Controller Clone() const;

  /// This controller's current Model (after its body-schema changes).
  const Model& model() const { return *model_; }
  const std::shared_ptr<const Model>& shared_model() const { return model_; }
  int nq() const { return model_->nq(); }
  /// Rows of the stacked task vector.
  int task_dim() const { return m_; }
  const ControllerOptions& options() const { return options_; }

  // ---- configuration (these may allocate)
  /// Adds a secondary cost to H (evaluated at every step, gradients summed). The controller
  /// owns its state from now on: do not evaluate the same cost object elsewhere meanwhile.
  void AddSecondaryCost(std::shared_ptr<SecondaryCost> cost);
  void ClearSecondaryCosts();
  const std::vector<std::shared_ptr<SecondaryCost>>& secondary_costs() const { return costs_; }

  /// Linked objects (L1, L2, …) for tasks that name them: the controller keeps a copy of
  /// `*links` (null: none). Called again after the attention changed (LinkedObjects::Update
  /// returned true): every task whose bodies now resolve differently is re-initialised at
  /// its new value x(q) with velocity J q̇ and its unspecified via-point components re-held
  /// there, so the reference does not jump; the other tasks keep their reference. Returns the
  /// number of tasks re-initialised. Throws InputError if an active task names a slot the
  /// table does not have (nothing changed then).
  int SetLinkedObjects(const LinkedObjects* links);
  /// The controller's table, or null.
  const LinkedObjects* linked_objects() const { return has_links_ ? &links_ : nullptr; }

  /// Sets the state (q̇ of size nq or empty for 0) and the time to 0; re-initialises the
  /// reference from x(q) and J q̇; via-points are kept, their unspecified components
  /// re-resolved from x(q). q within limit_tolerance of its limits is clamped (reported in
  /// last_report()). Throws InputError on a bad size, NaN, or q farther outside its limits.
  void Reset(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qdot);
  void Reset(const Eigen::Ref<const Eigen::VectorXd>& q) { Reset(q, Eigen::VectorXd()); }

  /// Replaces the active tasks. `gains`: one per task, one for all, or empty (defaults).
  /// The reference starts at x(q) with velocity J q̇; the via-points are cleared (targets hold
  /// the current values). Throws InputError on null tasks, duplicate names or bad gains.
  void SetTasks(std::vector<std::shared_ptr<const Task>> tasks, const std::vector<AttractorGains>& gains = {});
  const std::vector<std::shared_ptr<const Task>>& tasks() const { return tasks_; }
  int task_offset(int i) const { return offsets_[i]; }
  /// Index of the task named `name`; throws InputError if there is none.
  int TaskIndex(const std::string& name) const;

  /// Sets the via-points (times from now; attractor.h). Unspecified components start at the
  /// descriptors' current values. The reference is not touched (no jump); time restarts at 0.
  void SetViaPoints(const std::vector<ViaPoint>& via_points);
  /// Replaces the specified targets of the current via-points (m × K), no allocation.
  void SetViaPointTargets(const Eigen::Ref<const Eigen::MatrixXd>& targets) { attractor_.SetTargets(targets); }
  /// A via-point at `time` with targets for the named tasks; the others are unspecified.
  /// Throws InputError for an unknown task name or a target of the wrong size.
  ViaPoint MakeViaPoint(double time, const std::vector<std::pair<std::string, Eigen::VectorXd>>& targets) const;

  // ---- body schema (paper §V): one operation for the tree, the collision pairs, the links
  /// Re-hangs every change's body (with its subtree) under its parent, keeping its world pose
  /// at the current q, in one operation: the controller's Model is replaced by a copy with the
  /// changes (the previous Model is not modified), its Data refreshed, every secondary cost
  /// told (SecondaryCost::OnBodySchemaChange: a collision cost rebuilds its pairs at q), the
  /// linked objects re-read from the new Model (re-bound tasks re-initialised as in
  /// SetLinkedObjects). Task values do not jump (world poses are kept), the reference keeps
  /// its value and velocity. Throws InputError (as Attach in body_schema.h) with nothing
  /// changed.
  void ChangeBodySchema(std::span<const BodySchemaChange> changes);
  /// Grasp: `body` under `carrier`. Release: `body` under `support` (default the world).
  void Attach(int body, int carrier);
  void Detach(int body, int support = 0);
  void Attach(const std::string& body, const std::string& carrier);
  void Detach(const std::string& body, const std::string& support = "world");

  // ---- control
  /// One step of length dt > 0 from the internal state (the last command); returns q_{t+1}.
  const Eigen::VectorXd& Step(double dt);
  /// One step from a measured state: q (clamped within limit_tolerance, see the header) and
  /// q̇ (size nq, or empty: none measured). The IK step is position-level, so q̇ acts where a
  /// reference is re-initialised: SetTasks, re-binding (SetLinkedObjects) and body-schema
  /// changes made before the next step start their reference velocity at J q̇_measured
  /// (without a measurement, at the last commanded q̇). Afterwards q() and qdot() are the
  /// command (q_{t+1}, δq_t/Δt); the report says what was clamped. Throws InputError for bad
  /// sizes, NaN, dt ≤ 0 or a joint farther outside its limits than limit_tolerance.
  const StepReport& Step(const Eigen::Ref<const Eigen::VectorXd>& q_measured,
                         const Eigen::Ref<const Eigen::VectorXd>& qdot_measured, double dt);
  /// Same, keeping the last commanded q̇; returns the command q_{t+1}.
  const Eigen::VectorXd& Step(const Eigen::Ref<const Eigen::VectorXd>& q_measured, double dt);

  /// True if the active targets are met: the attractor has reached its last via-point's
  /// interval (or there are none) and every component of that target is within `tolerance`
  /// (task units: m, rad) of the task values at the start of the last step (the measured
  /// state in closed loop), measured by each task's own Error. Also true when only the held
  /// current values are targets and they are held.
  /// Not const: evaluates the tasks' Error into the controller's scratch (no allocation).
  /// Throws InputError for a negative tolerance.
  bool Reached(double tolerance);
  /// max_i |Δe_i(target, x_t)| behind Reached, whatever the active via-point (0 without tasks).
  double TargetError();

  const StepReport& last_report() const { return report_; }
  const ControllerCounters& counters() const { return counters_; }

  // ---- state and quantities of the last step
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& qdot() const { return qdot_; }
  double time() const { return attractor_.time(); }
  const Attractor& attractor() const { return attractor_; }
  const IkSolver& ik() const { return ik_; }
  /// Kinematics at the start of the last step (q_t), or at the last Reset/SetTasks/change.
  const Data& data() const { return data_; }
  /// Task values x_t and Jacobian J_t at the start of the last step (m, m × nq).
  const Eigen::VectorXd& task_values() const { return x_; }
  const Eigen::MatrixXd& jacobian() const { return J_; }
  /// Feedback e_t = K Δe(r_{t+1}, x_t) of the last step (m).
  const Eigen::VectorXd& task_error() const { return e_; }
  /// H(q_t) and ∂H/∂q(q_t) of the last step.
  double secondary_value() const { return H_; }
  const Eigen::VectorXd& secondary_gradient() const { return grad_; }
  /// The last step δq_t.
  const Eigen::VectorXd& step() const { return dq_; }

  /// Task values at the current state q (forward kinematics into data()).
  void CurrentTaskValues(Eigen::Ref<Eigen::VectorXd> x);

 private:
  Controller(const Controller&) = default;  // shallow in the costs: Clone() deep-copies them
  // Checks q (size, finite, limits within the tolerance) and writes it clamped into q_.
  void TakeState(const Eigen::Ref<const Eigen::VectorXd>& q, const char* what);
  // FK at q_, task values and Jacobian into x_, J_.
  void EvaluateTasks(bool jacobian);
  // Re-initialises the reference of the tasks whose bodies resolve differently under the
  // table `links` than under `before` (per task: effector, reference, frame); returns their count.
  int Rebind(const std::vector<std::array<int, 3>>& before);
  std::vector<std::array<int, 3>> ResolvedBodies(const LinkedObjects* links) const;
  // Velocity that re-initialised references start from (see Step).
  const Eigen::VectorXd& ReinitVelocity() const { return reinit_measured_ ? qdot_reinit_ : qdot_; }

  std::shared_ptr<const Model> model_;
  ControllerOptions options_;
  Data data_;
  TaskScratch task_scratch_;
  IkSolver ik_;
  Attractor attractor_;
  LinkedObjects links_;
  bool has_links_ = false;
  std::vector<std::shared_ptr<const Task>> tasks_;
  std::vector<int> offsets_;
  std::vector<std::shared_ptr<SecondaryCost>> costs_;
  int m_ = 0;
  Eigen::VectorXd q_, qdot_, qdot_reinit_, x_, e_, grad_, dq_, err_;
  bool reinit_measured_ = false;
  Eigen::MatrixXd J_;
  double H_ = 0.0;
  StepReport report_;
  ControllerCounters counters_;
};

}  // namespace motif
