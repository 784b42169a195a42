#pragma once
/// Forward sensitivities of a rollout with respect to the via-point variables, for a
/// Gauss–Newton model of the movement cost (issue 11).
///
/// θ ∈ ℝᴾ (P = K·d, movement_problem.h) enters the rollout only through the attractor, which is
/// linear: ∂r_t/∂θ follows the attractor recursion itself,
///     Ṽ_{t+1} = Ṽ_t + Δt (ω² (Ã_t − R̃_t) − 2ζω Ṽ_t),   R̃_{t+1} = R̃_t + Δt Ṽ_{t+1},
/// with Ã_t(i, k·d + j) = 1 when task row i = rows[j] of the via-point active at step t takes its
/// value from via-point k (Attractor::sources), R̃_0 = Ṽ_0 = 0. The IK step t (rollout.h)
///     y = A⁻¹ (s e − J b + J z),  δq = W⁻¹ Jᵀ y − z + b,  q_{t+1} = q_t + δq
/// is linearised along the P directions S_t = ∂q_t/∂θ (nq × P), S_0 = 0, from the rollout's
/// record (J_t, the Cholesky factor of A_t, W⁻¹_t, y_t, z_t, s_t, saturation, b_t):
///     de = K (∂Err/∂r R̃_{t+1} + ∂Err/∂x J S_t),   dz = s α W⁻¹ ∇²H S_t,
///     db = −S_t on joints held at a position bound (0 at a velocity bound, 0 elsewhere),
///     dy = A⁻¹ (s de − J db + J dz − dJ b + dJ z − dA y),   dA = dJ W⁻¹ Jᵀ + J W⁻¹ dJᵀ,
///     S_{t+1} = S_t + W⁻¹ (dJᵀ y + Jᵀ dy) − dz + db.
/// dJ = J̇(S_t column) is the derivative of the task Jacobian along a direction. Two modes:
///  - kRecordedJacobians (the Gauss–Newton model): dJ = 0, the step is linearised with J_t held
///    fixed, which is what a rollout record gives for free. The dropped terms are of the order
///    |y| |∂J/∂q| per step (y is one step's worth of motion), so the task-space part of S_t is
///    accurate (the feedback corrects it every step), the null-space part drifts.
///    Cost: O(nq·m·P) per step, no kinematics.
///  - kExact: dJ by central differences of the stacked task Jacobian along each column of S_t
///    (2 Jacobian evaluations per column and step, about 2P rollouts): the exact tangent of the
///    rollout away from switches; for tests and diagnosis.
/// Both hold the velocity scale s_t fixed (its derivative through the scaling joint is not
/// propagated), so a step with s_t < 1 is linearised as if s_t were a constant; the joint
/// saturation set is fixed, as in the adjoint (adjoint.h).
///
/// The Gauss–Newton Hessian of a cost C = Σ ρ², ρ over all sum-of-squares roots of the cost
/// terms (costs.h, Roots), is B = 2 J_ρᵀ J_ρ with J_ρ = ∂ρ/∂q_t · S_t (plus ∂ρ/∂q_{t+1}·S_{t+1}
/// for step roots): symmetric positive semi-definite, P × P. MovementProblem builds it in one
/// pass over the states next to the cost terms (movement_problem.h); tests/optim/
/// gauss_newton_test.cc checks J_ρ against central differences of the root vector.
#include "solver/controller.h"
#include "solver/rollout.h"

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace motif::opt {

enum class SensitivityMode { kRecordedJacobians, kExact };
const char* SensitivityModeName(SensitivityMode mode);

class RolloutSensitivity {
 public:
  /// Starts at S_0 = 0 for the rollout `r` of controller `c` (its record is needed) and the
  /// optimised task rows `rows` (θ = K via-points × rows.size()). Throws InputError when the
  /// rollout has no record or the rows are out of range. Allocates only when sizes change.
  void Start(const Controller& c, const RolloutResult& r, const std::vector<int>& rows);
  /// S_t (nq × P) of the current state t (0 after Start).
  const Eigen::MatrixXd& S() const { return S_; }
  /// The number of leading columns of S_t that can be nonzero: a via-point's variables reach
  /// the rollout only once it (or a later via-point taking its value) becomes active, and the
  /// via-points are active in order, so the columns of later via-points are still zero. Step
  /// works on these columns only (the others stay exactly 0); callers may too.
  int active_columns() const { return active_; }
  int t() const { return t_; }
  int num_variables() const { return P_; }
  /// Advances S_t to S_{t+1}. `data` holds the kinematics of q_t (ForwardKinematics done; used
  /// by the secondary costs' Hessian-vector products), `links` the controller's linked objects.
  void Step(const Controller& c, const RolloutResult& r, const Data& data, const LinkedObjects* links,
            SensitivityMode mode);

 private:
  void StackedJacobian(const Controller& c, const LinkedObjects* links, const Eigen::Ref<const Eigen::VectorXd>& q,
                       Eigen::MatrixXd& J);

  int t_ = 0, P_ = 0, d_ = 0, active_ = 0;
  std::vector<int> row_of_;     // task row → index j in rows, or −1
  std::vector<int> width_;      // via-point k → columns its targets reach: d·(1 + latest source)
  Eigen::MatrixXd S_, R_, V_, A_;  // nq × P; m × P (reference, velocity, target)
  Eigen::MatrixXd dE_, rhs_, JtY_, dz_, tmp_, dEr_, dEx_, dJ_, Jp_, Jm_, dJy_;
  Eigen::VectorXd xs_, qp_, hv_, col_;
  std::unique_ptr<Data> data_;  // kExact: kinematics at q ± h v
};

}  // namespace motif::opt
