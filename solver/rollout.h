#pragma once
/// Rollout: the controller run from q₀ for T steps of Δt, with the joint and task trajectories
/// and a per-step record of everything an adjoint (backpropagation through time, DESIGN.md
/// "Exact gradients through the rollout") needs without recomputing the forward pass.
///
/// Step t (t = 0 … T−1) maps (q_t, r_t, v_t) to (q_{t+1}, r_{t+1}, v_{t+1}):
///     a_t = target of via-point active[t];   r_{t+1}, v_{t+1} from the attractor (linear);
///     x_t = x(q_t), J_t = J(q_t),  e_t = K Δe(r_{t+1}, x_t);
///     z_t = s_t α Δt W⁻¹_t ∂H/∂q(q_t)ᵀ,  A_t = J_t W⁻¹_t J_tᵀ + λI = L_t L_tᵀ,
///     y_t = A_t⁻¹ (s_t e_t − J_t b_t + J_t z_t),
///     q_{t+1} = q_t + W⁻¹_t J_tᵀ y_t − z_t + b_t            (then the safety clamp, normally idle)
/// with W⁻¹_t the effective inverse metric (0 on saturated joints), b_t the fixed step of the
/// saturated joints, s_t the velocity scale (ik.h). With nothing saturated and s_t = 1 this is
/// the DESIGN.md step Φ = W⁻¹Jᵀy, y = A⁻¹(e + Jz), z = αΔt W⁻¹∂Hᵀ; the record keeps J_t, L_t,
/// y_t, W⁻¹_t, z_t, ∂H/∂q, s_t and its joint, the saturation codes and b_t, so the reverse pass
/// needs only vector–Jacobian products of the tasks and the secondary cost's Hessian-vector
/// products (SecondaryCost::AddHessianTimes), and AttractorAdjoint for r → via-points.
#include "solver/controller.h"

#include <Eigen/Core>

#include <vector>

namespace motif {

struct RolloutOptions {
  int steps = 100;     ///< T ≥ 0
  double dt = 0.01;    ///< Δt > 0
  bool record = true;  ///< fill the per-step record (jacobian … saturated_step)
};

/// Trajectories of a rollout. Column t belongs to time t·Δt; "× (T+1)" arrays hold the states
/// t = 0 … T, "× T" arrays the steps t = 0 … T−1.
struct RolloutResult {
  int steps = 0, nq = 0, m = 0;
  double dt = 0.0;

  Eigen::VectorXd time;                ///< T+1
  Eigen::MatrixXd q;                   ///< nq × (T+1)
  Eigen::MatrixXd qdot;                ///< nq × (T+1): q̇_0 given, q̇_{t+1} = δq_t / Δt
  Eigen::MatrixXd x;                   ///< m × (T+1): task values x(q_t)
  Eigen::MatrixXd reference;           ///< m × (T+1): attractor reference r_t (r_0 = x_0)
  Eigen::MatrixXd reference_velocity;  ///< m × (T+1): v_t
  Eigen::MatrixXd target;              ///< m × T: attractor target a_t
  std::vector<int> active;             ///< T: via-point of step t (−1: none)
  Eigen::MatrixXd error;               ///< m × T: feedback e_t (before the scale s_t)
  Eigen::VectorXd secondary_value;     ///< T: H(q_t)

  // ---- per-step record (when RolloutOptions::record)
  Eigen::MatrixXd jacobian;            ///< m × (nq·T): J_t in columns t·nq …
  Eigen::MatrixXd cholesky;            ///< m × (m·T): lower factor L_t in columns t·m …
  Eigen::MatrixXd y;                   ///< m × T
  Eigen::MatrixXd winv;                ///< nq × T: effective W⁻¹ diagonal
  Eigen::MatrixXd z;                   ///< nq × T
  Eigen::MatrixXd secondary_gradient;  ///< nq × T: ∂H/∂q at q_t
  Eigen::VectorXd scale;               ///< T: s_t
  std::vector<int> scale_joint;        ///< T: joint that set s_t (−1 if s_t = 1)
  Eigen::Matrix<signed char, Eigen::Dynamic, Eigen::Dynamic> saturation;  ///< nq × T (ik.h codes)
  Eigen::MatrixXd saturated_step;      ///< nq × T: b_t

  // ---- summaries (always filled)
  int scaled_steps = 0;                ///< steps with s_t < 1
  int saturated_steps = 0;             ///< steps with a saturated joint
  int clamped_steps = 0;               ///< steps where the safety clamp acted (should be 0)
  /// Smallest distance of any q_t,i to its position limits (absolute, rad or m; +inf if no
  /// joint is limited) and largest |q̇_t,i| / v_max,i over the trajectory.
  double min_limit_distance = 0.0;
  double max_velocity_ratio = 0.0;

  /// J_t (m × nq) and L_t (lower triangular m × m) of step t.
  auto J(int t) const { return jacobian.middleCols(static_cast<Eigen::Index>(t) * nq, nq); }
  auto L(int t) const {
    return cholesky.middleCols(static_cast<Eigen::Index>(t) * m, m).triangularView<Eigen::Lower>();
  }
};

/// Resets `controller` to (q0, q̇0) (Controller::Reset: reference from x(q0), via-points
/// re-resolved) and runs options.steps steps. `out` is resized only when its sizes differ, so
/// repeated rollouts of the same problem do not allocate. q̇0 empty: zero. Throws InputError
/// on bad options or a bad start state.
void Rollout(Controller& controller, const Eigen::Ref<const Eigen::VectorXd>& q0,
             const Eigen::Ref<const Eigen::VectorXd>& qdot0, const RolloutOptions& options, RolloutResult* out);
RolloutResult Rollout(Controller& controller, const Eigen::Ref<const Eigen::VectorXd>& q0,
                      const RolloutOptions& options);

}  // namespace motif
