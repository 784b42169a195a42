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
#include "solver/optim/residual.h"

#include <memory>
#include <string>
#include <vector>

namespace motif::opt {

/// Every term here is activation ∘ residual (residual.h, activation.h), summed over the
/// states, and follows the one gradient convention: `grad` (size nq, or nq × (T+1) for a
/// trajectory term) is added to, null asks for the value only.
/// The least-squares form of a term at one state (or one step), for a Gauss–Newton model:
/// ℓ = Σ_k ρ_k², k over the term's fixed list of num_roots() roots. A term writes only the
/// roots that are not zero there (a barrier beyond its margin writes nothing): row i is root
/// index[i], value rho[i], and D.row(i) = ∂ρ_{index[i]}/∂q · S for the sensitivity S (nq × P)
/// the caller gives (S = I gives ∂ρ/∂q itself). The Gauss–Newton Hessian of the term is then
/// 2 DᵀD (gauss_newton.h). Buffers grow on first use and are reused (no allocation after).
struct Roots {
  int count = 0;
  int cols = 0;  ///< P: the columns of D in use (D may have more, from a wider S before)
  std::vector<int> index;
  Eigen::VectorXd rho;
  Eigen::MatrixXd D;
  /// count = 0 with room for `rows` rows of P columns.
  void Reset(int rows, int P);
  /// Appends root k with value ρ; returns the row of D to fill (its first `cols` entries).
  Eigen::Block<Eigen::MatrixXd> Add(int k, double rho_k);
  /// The filled part of D: count × cols.
  auto Filled() const { return D.topLeftCorner(count, cols); }
};

class StateTerm {
 public:
  virtual ~StateTerm() = default;
  virtual std::string name() const = 0;
  /// ℓ_t(q_t); if grad is non-null, adds ∂ℓ_t/∂q_t to it (size nq).
  virtual double Evaluate(const State& s, Eigen::VectorXd* grad) = 0;
  /// Number of roots of the least-squares form ℓ_t = Σ_k ρ_k(q_t)² per state (at most that
  /// many rows are written), or −1 if the term is not a sum of squares.
  virtual int num_roots(const Model& /*model*/) const { return -1; }
  /// Evaluate, and also the roots at this state (Roots) with D = ∂ρ/∂q_t · S. Same value and
  /// gradient as Evaluate. Throws std::logic_error for a term without a least-squares form.
  virtual double EvaluateRoots(const State& s, Eigen::VectorXd* grad, const Eigen::Ref<const Eigen::MatrixXd>& S,
                               Roots& roots);
};

class TrajectoryTerm {
 public:
  virtual ~TrajectoryTerm() = default;
  virtual std::string name() const = 0;
  /// C(Q) for Q = [q_0 … q_T]; if G is non-null, adds ∂C/∂Q to it (nq × (T+1)).
  virtual double Evaluate(const Eigen::MatrixXd& Q, double dt, Eigen::MatrixXd* G) = 0;
  /// Least-squares form over consecutive states, C = Σ_{t<T} Σ_k ρ_k(q_t, q_{t+1})²: roots per
  /// step, or −1 if the term is not a sum of squares of such roots.
  virtual int num_step_roots(int /*nq*/) const { return -1; }
  /// The roots of step t → t+1 with D = ∂ρ/∂q_t · S_t + ∂ρ/∂q_{t+1} · S_{t+1}. Throws
  /// std::logic_error for a term without that form.
  virtual void StepRoots(const Eigen::Ref<const Eigen::VectorXd>& q_t, const Eigen::Ref<const Eigen::VectorXd>& q_t1,
                         double dt, const Eigen::Ref<const Eigen::MatrixXd>& S_t,
                         const Eigen::Ref<const Eigen::MatrixXd>& S_t1, Roots& roots);
};

/// Names of every cost term kind defined here, in declaration order ("imitation",
/// "final_target", "collision", "joint_limits", "smoothness"); the finite-difference test
/// runs over each of them.
const std::vector<std::string>& CostTermNames();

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

/// Imitation: ℓ_t = (1/(T+1)) rᵀ P_t r, the weighted quadratic of the task residual
/// r = x_t − μ_t (TaskResidual), μ_t, Σ_t the statistics at s = t/T and P_t = (Σ_t +
/// min_variance·I)⁻¹. Precise where the demonstrations agree (small Σ), loose where they vary.
/// The 1/(T+1) makes C the mean Mahalanobis distance², independent of the step size.
/// ∂ℓ/∂q = (2/(T+1)) J_rᵀ P_t r. Roots (d): ρ = U_t r / √(T+1) with P_t = U_tᵀ U_t (Cholesky),
/// ∂ρ/∂q = U_t J_r / √(T+1).
class ImitationTerm final : public StateTerm {
 public:
  ImitationTerm(TaskStack task, TaskStatistics stats, double min_variance = 1e-8);
  std::string name() const override { return "imitation"; }
  double Evaluate(const State& s, Eigen::VectorXd* grad) override;
  int num_roots(const Model&) const override { return stats_.dim(); }
  double EvaluateRoots(const State& s, Eigen::VectorXd* grad, const Eigen::Ref<const Eigen::MatrixXd>& S,
                       Roots& roots) override;
  /// Per-state Mahalanobis distance² of the last evaluations (indexed by t; for reports).
  const std::vector<double>& distances() const { return d2_; }
  const TaskStatistics& statistics() const { return stats_; }
  const TaskStack& task() const { return residual_.task(); }
  /// P_t and μ_t for a trajectory of T steps (computed on the first evaluation with that T).
  const Eigen::MatrixXd& precision(int t) const { return precision_[t]; }
  const Eigen::VectorXd& mean(int t) const { return mu_[t]; }
  TaskResidual& residual() { return residual_; }

 private:
  void Prepare(int T);
  TaskResidual residual_;
  TaskStatistics stats_;
  double min_variance_;
  int prepared_T_ = -1;
  std::vector<Eigen::VectorXd> mu_;
  std::vector<Eigen::MatrixXd> precision_;
  std::vector<Eigen::MatrixXd> root_;  // U_t, P_t = U_tᵀ U_t
  std::vector<double> d2_;
  Eigen::VectorXd Pr_;
  Eigen::MatrixXd JS_;
};

/// Final target: ℓ_T = rᵀ P r at the last state only, r = x_T − x* (TaskResidual),
/// P = diag(1/σ²); zero elsewhere. ∂ℓ_T/∂q = 2 J_rᵀ P r. Roots (d, at t = T only):
/// ρ_i = r_i/σ_i, ∂ρ_i/∂q = J_r,i/σ_i.
class FinalTargetTerm final : public StateTerm {
 public:
  FinalTargetTerm(TaskStack task, Eigen::VectorXd target, Eigen::VectorXd sigma, std::vector<bool> wrap = {});
  std::string name() const override { return "final_target"; }
  double Evaluate(const State& s, Eigen::VectorXd* grad) override;
  int num_roots(const Model&) const override { return static_cast<int>(target_.size()); }
  double EvaluateRoots(const State& s, Eigen::VectorXd* grad, const Eigen::Ref<const Eigen::MatrixXd>& S,
                       Roots& roots) override;
  const Eigen::VectorXd& target() const { return target_; }
  const Eigen::VectorXd& precision() const { return precision_; }
  TaskResidual& residual() { return residual_; }

 private:
  TaskResidual residual_;
  Eigen::VectorXd target_, precision_, Pr_;
  Eigen::MatrixXd JS_;
};

/// Collision proximity: ℓ_t = Δt Σ_k h(d_k), the cubic barrier h(d) = b(d/d_s) (activation.h)
/// of the distance residual (DistanceResidual: every shape pair of the selected body pairs,
/// d_s = `margin`); a time integral, so its scale does not depend on Δt.
/// ∂ℓ/∂q = Δt Σ_k h′(d_k) n_kᵀ (J_T(p_b) − J_T(p_a)). Roots (one per shape pair, written for
/// the pairs within the margin): ρ_k = √Δt (1 − d_k/d_s)^{3/2} (CubicBarrierRoot), ∂ρ_k/∂q =
/// √Δt ρ′(d_k/d_s)/d_s · ∂d_k/∂q.
class CollisionTerm final : public StateTerm {
 public:
  CollisionTerm(std::shared_ptr<const CollisionModel> cmodel, std::vector<int> pairs, double margin);
  std::string name() const override { return "collision"; }
  double Evaluate(const State& s, Eigen::VectorXd* grad) override;
  int num_roots(const Model&) const override { return residual_.size(); }
  double EvaluateRoots(const State& s, Eigen::VectorXd* grad, const Eigen::Ref<const Eigen::MatrixXd>& S,
                       Roots& roots) override;
  double margin() const { return residual_.cutoff(); }
  const std::vector<int>& pairs() const { return residual_.pairs(); }
  const CollisionModel& collision_model() const { return residual_.collision_model(); }
  DistanceResidual& residual() { return residual_; }

 private:
  DistanceResidual residual_;
  Eigen::VectorXd row_;
};

/// Joint limits: ℓ_t = Δt Σ_i [b(u_lo,i) + b(u_hi,i)], the cubic barrier of the joint-limit
/// residual (JointLimitResidual, band m_i = `margin_fraction` · (hi_i − lo_i)): zero in the
/// middle of the range, C² at the band's edge, growing towards and past the limit.
/// Continuous joints are not penalised. Roots (2 per coordinate, written inside a band):
/// ρ = √Δt s^{3/2} of the depth s = 1 − u, ∂ρ/∂q_i = ∓ √Δt (3/2) s^{1/2} / m_i.
class JointLimitTerm final : public StateTerm {
 public:
  explicit JointLimitTerm(const Model& model, double margin_fraction = 0.1);
  std::string name() const override { return "joint_limits"; }
  double Evaluate(const State& s, Eigen::VectorXd* grad) override;
  int num_roots(const Model& model) const override { return 2 * model.nq(); }
  double EvaluateRoots(const State& s, Eigen::VectorXd* grad, const Eigen::Ref<const Eigen::MatrixXd>& S,
                       Roots& roots) override;
  const JointLimitResidual& residual() const { return residual_; }

 private:
  JointLimitResidual residual_;
};

/// Smoothness / effort: C = Σ_{t<T} |q_{t+1} − q_t|²_W / Δt = Σ Δt |q̇_t|²_W (W = diag(w)),
/// the time integral of the squared joint speed: the weighted quadratic of the residual
/// q_{t+1} − q_t with weight W/Δt. Roots (nq per step, written where w_i > 0):
/// ρ_i = √(w_i/Δt) (q_{t+1,i} − q_{t,i}).
class SmoothnessTerm final : public TrajectoryTerm {
 public:
  explicit SmoothnessTerm(Eigen::VectorXd joint_weights);
  std::string name() const override { return "smoothness"; }
  double Evaluate(const Eigen::MatrixXd& Q, double dt, Eigen::MatrixXd* G) override;
  int num_step_roots(int nq) const override { return nq; }
  void StepRoots(const Eigen::Ref<const Eigen::VectorXd>& q_t, const Eigen::Ref<const Eigen::VectorXd>& q_t1, double dt,
                 const Eigen::Ref<const Eigen::MatrixXd>& S_t, const Eigen::Ref<const Eigen::MatrixXd>& S_t1,
                 Roots& roots) override;
  const Eigen::VectorXd& weights() const { return w_; }

 private:
  Eigen::VectorXd w_, dq_, wdq_;
};

/// Smallest distance of any joint to its limit along Q (absolute, rad or m; +inf when no
/// joint is limited). Negative means a limit was crossed.
double JointLimitMargin(const Model& model, const Eigen::MatrixXd& Q);

}  // namespace motif::opt
