#pragma once
/// Cost terms of the movement optimisation, evaluated on the states of a rollout.
///
/// A rollout gives states q_0 … q_T at times t·Δt. Every term here is a function of that
/// trajectory, C(q_0 … q_T), and returns with its value the gradient with respect to every
/// state, G = [∂C/∂q_0 … ∂C/∂q_T] (nq × (T+1)). The adjoint pass of the rollout turns G into
/// the gradient with respect to the via-points, so a term never needs to know about them.
///
/// Most terms are sums over states, C = Σ_t ℓ_t(q_t); they implement StateTerm and see the
/// kinematics of one state at a time (forward kinematics is computed once per state and shared
/// by all terms). Terms that couple neighbouring states (smoothness) implement TrajectoryTerm.
///
/// Every term's gradient has a finite-difference twin in tests/optim/costs_test.cc.
#include "model/collision.h"
#include "model/kinematics.h"
#include "model/linked_objects.h"
#include "model/tasks.h"

#include <memory>
#include <string>
#include <vector>

namespace motif::opt {

/// One state of a trajectory: q_t with its kinematics (ForwardKinematics done), t ∈ [0, T].
struct State {
  const Model& model;
  const Data& data;
  const LinkedObjects* links;
  int t;
  int T;
  double dt;
};

class StateTerm {
 public:
  virtual ~StateTerm() = default;
  virtual std::string name() const = 0;
  /// ℓ_t(q_t); if grad is non-null, adds ∂ℓ_t/∂q_t to it (size nq).
  virtual double Evaluate(const State& s, Eigen::VectorXd* grad) = 0;
};

class TrajectoryTerm {
 public:
  virtual ~TrajectoryTerm() = default;
  virtual std::string name() const = 0;
  /// C(Q) for Q = [q_0 … q_T]; if G is non-null, adds ∂C/∂Q to it (nq × (T+1)).
  virtual double Evaluate(const Eigen::MatrixXd& Q, double dt, Eigen::MatrixXd* G) = 0;
};

/// Several task descriptors stacked into one task space, x = [x_1; x_2; …], J likewise (e.g.
/// position of L1 in L2 and the polar angles of L1's axis in L2).
class TaskStack {
 public:
  explicit TaskStack(std::vector<std::shared_ptr<const Task>> tasks);
  int dim() const { return dim_; }
  const std::vector<std::shared_ptr<const Task>>& tasks() const { return tasks_; }
  /// x (dim) and J (dim × nq); throws InputError on size mismatches.
  void Compute(const Model& model, const Data& data, const LinkedObjects* links, Eigen::VectorXd& x,
               Eigen::MatrixXd& J) const;

 private:
  std::vector<std::shared_ptr<const Task>> tasks_;
  int dim_ = 0;
};

/// Time-varying Gaussian statistics of a task: μ(s), Σ(s) at normalised time s ∈ [0, 1], from
/// N samples (s_k, μ_k, Σ_k), linearly interpolated. `wrap` marks angle components whose
/// differences are wrapped into (−π, π].
struct TaskStatistics {
  std::vector<double> time;
  Eigen::MatrixXd mean;                     ///< N × d
  std::vector<Eigen::MatrixXd> covariance;  ///< N of d × d
  std::vector<bool> wrap;                   ///< d (empty: none)

  int dim() const { return static_cast<int>(mean.cols()); }
  /// μ(s) and Σ(s); throws InputError if the statistics are inconsistent.
  void At(double s, Eigen::Ref<Eigen::VectorXd> mu, Eigen::Ref<Eigen::MatrixXd> sigma) const;
};

/// Imitation: ℓ_t = (1/(T+1)) (x_t − μ_t)ᵀ Σ_t⁻¹ (x_t − μ_t), x_t the task's value at q_t and
/// μ_t, Σ_t the statistics at s = t/T (Σ regularised by `min_variance`·I). Precise where the
/// demonstrations agree (small Σ), loose where they vary. The 1/(T+1) makes C the mean
/// Mahalanobis distance², independent of the step size. ∂ℓ/∂q = (2/(T+1)) Jᵀ Σ⁻¹ (x − μ).
class ImitationTerm final : public StateTerm {
 public:
  ImitationTerm(TaskStack task, TaskStatistics stats, double min_variance = 1e-8);
  std::string name() const override { return "imitation"; }
  double Evaluate(const State& s, Eigen::VectorXd* grad) override;
  /// Per-state Mahalanobis distance² of the last evaluations (indexed by t; for reports).
  const std::vector<double>& distances() const { return d2_; }
  const TaskStatistics& statistics() const { return stats_; }
  const TaskStack& task() const { return task_; }

 private:
  void Prepare(int T);
  TaskStack task_;
  TaskStatistics stats_;
  double min_variance_;
  int prepared_T_ = -1;
  std::vector<Eigen::VectorXd> mu_;
  std::vector<Eigen::MatrixXd> precision_;
  std::vector<double> d2_;
  Eigen::VectorXd x_, r_;
  Eigen::MatrixXd J_;
};

/// Final target: ℓ_T = (x_T − x*)ᵀ P (x_T − x*) at the last state only (P = diag(1/σ²)),
/// zero elsewhere. ∂ℓ_T/∂q = 2 Jᵀ P (x − x*).
class FinalTargetTerm final : public StateTerm {
 public:
  FinalTargetTerm(TaskStack task, Eigen::VectorXd target, Eigen::VectorXd sigma, std::vector<bool> wrap = {});
  std::string name() const override { return "final_target"; }
  double Evaluate(const State& s, Eigen::VectorXd* grad) override;

 private:
  TaskStack task_;
  Eigen::VectorXd target_, precision_;
  std::vector<bool> wrap_;
  Eigen::VectorXd x_, r_;
  Eigen::MatrixXd J_;
};

/// Collision proximity: ℓ_t = Δt Σ_pairs Σ_shapes h(d), h from model/collision.h
/// (ProximityPenalty, zero beyond `margin`), over the selected body pairs; a time integral,
/// so its scale does not depend on Δt. Also records the minimum distance along the trajectory.
class CollisionTerm final : public StateTerm {
 public:
  CollisionTerm(std::shared_ptr<const CollisionModel> cmodel, std::vector<int> pairs, double margin);
  std::string name() const override { return "collision"; }
  double Evaluate(const State& s, Eigen::VectorXd* grad) override;
  double margin() const { return margin_; }
  const std::vector<int>& pairs() const { return pairs_; }
  const CollisionModel& collision_model() const { return *cmodel_; }

 private:
  std::shared_ptr<const CollisionModel> cmodel_;
  CollisionData cdata_;
  std::vector<int> pairs_;
  double margin_;
  Eigen::VectorXd g_;
};

/// Joint limits: ℓ_t = Δt Σ_i [h((q_i − lo_i)/m_i) + h((hi_i − q_i)/m_i)] with
/// h(u) = (1 − u)³ for u < 1 and 0 beyond, m_i = `margin_fraction` · (hi_i − lo_i): zero in
/// the middle of the range, C² at the margin, growing towards and past the limit.
/// Continuous joints are not penalised.
class JointLimitTerm final : public StateTerm {
 public:
  explicit JointLimitTerm(const Model& model, double margin_fraction = 0.1);
  std::string name() const override { return "joint_limits"; }
  double Evaluate(const State& s, Eigen::VectorXd* grad) override;

 private:
  Eigen::VectorXd lower_, upper_, margin_;
};

/// Smoothness / effort: C = Σ_{t<T} |q_{t+1} − q_t|²_W / Δt = Σ Δt |q̇_t|²_W (W = diag(w)),
/// the time integral of the squared joint speed.
class SmoothnessTerm final : public TrajectoryTerm {
 public:
  explicit SmoothnessTerm(Eigen::VectorXd joint_weights);
  std::string name() const override { return "smoothness"; }
  double Evaluate(const Eigen::MatrixXd& Q, double dt, Eigen::MatrixXd* G) override;

 private:
  Eigen::VectorXd w_;
};

/// Smallest distance of any joint to its limit along Q (absolute, rad or m; +inf when no
/// joint is limited). Negative means a limit was crossed.
double JointLimitMargin(const Model& model, const Eigen::MatrixXd& Q);

}  // namespace motif::opt
