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
/// The Model is held by reference: body-schema changes (Attach/Detach) made between steps are
/// seen by the next step. Tasks are shared, not copied; their scratch makes a task usable by
/// one controller at a time.
#include "model/linked_objects.h"
#include "model/tasks.h"
#include "solver/attractor.h"
#include "solver/ik.h"
#include "solver/secondary_cost.h"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace motif {

struct ControllerOptions {
  IkOptions ik;
  double feedback_gain = 1.0;  ///< K ∈ (0, 1]: fraction of the task error corrected per step
};

class Controller {
 public:
  /// The controller starts at the neutral configuration with no tasks. Throws InputError for
  /// bad options.
  explicit Controller(const Model& model, const ControllerOptions& options = {});

  const Model& model() const { return *model_; }
  int nq() const { return model_->nq(); }
  /// Rows of the stacked task vector.
  int task_dim() const { return m_; }
  const ControllerOptions& options() const { return options_; }

  // ---- configuration (these may allocate)
  /// Adds a secondary cost to H (evaluated at every step, gradients summed).
  void AddSecondaryCost(std::shared_ptr<SecondaryCost> cost);
  void ClearSecondaryCosts();
  const std::vector<std::shared_ptr<SecondaryCost>>& secondary_costs() const { return costs_; }
  /// Table for tasks on linked objects (L1, L2, …); may be null. Not owned.
  void SetLinkedObjects(const LinkedObjects* links) { links_ = links; }

  /// Sets the state (q inside the limits, q̇ of size nq or empty for 0) and the time to 0;
  /// re-initialises the reference from x(q) and J q̇; via-points are kept, their unspecified
  /// components re-resolved from x(q). Throws InputError on a bad size, NaN or q outside limits.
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

  // ---- control
  /// One step of length dt > 0 from the internal state; returns the commanded q_{t+1}.
  const Eigen::VectorXd& Step(double dt);
  /// Same from a measured state (q̇ kept from the last command).
  const Eigen::VectorXd& Step(const Eigen::Ref<const Eigen::VectorXd>& q_measured, double dt);

  // ---- state and quantities of the last step
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& qdot() const { return qdot_; }
  double time() const { return attractor_.time(); }
  const Attractor& attractor() const { return attractor_; }
  const IkSolver& ik() const { return ik_; }
  /// Kinematics at the start of the last step (q_t), or at the last Reset/SetTasks.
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
  void CheckState(const Eigen::Ref<const Eigen::VectorXd>& q, const char* what) const;
  // FK at q_, task values and Jacobian into x_, J_.
  void EvaluateTasks(bool jacobian);

  const Model* model_;
  ControllerOptions options_;
  Data data_;
  IkSolver ik_;
  Attractor attractor_;
  const LinkedObjects* links_ = nullptr;
  std::vector<std::shared_ptr<const Task>> tasks_;
  std::vector<int> offsets_;
  std::vector<std::shared_ptr<SecondaryCost>> costs_;
  int m_ = 0;
  Eigen::VectorXd q_, qdot_, x_, e_, grad_, dq_;
  Eigen::MatrixXd J_;
  double H_ = 0.0;
};

}  // namespace motif
