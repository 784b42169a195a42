#pragma once
/// One whole-body IK step (paper eq. (4), DESIGN.md "Whole-body IK"):
///
///     δq = J# e − α Δt (I − J# J) W⁻¹ (∂H/∂q)ᵀ,   J# = W⁻¹ Jᵀ (J W⁻¹ Jᵀ + λ I)⁻¹
///
/// J (m × nq) stacks the active task Jacobians, e (m) the task feedback, W = diag(w) a joint
/// metric (w_i > 0: a large w_i makes joint i move less), λ ≥ 0 a damping that bounds the step
/// near singularities (singularity-robust inverse), H a secondary cost (secondary_cost.h).
/// α is a rate (1/s): the null-space step is proportional to Δt, so the posture drifts at a
/// speed independent of the control period. Computed without forming n × n matrices:
///
///     z = α Δt W⁻¹ ∂Hᵀ,   A = J W⁻¹ Jᵀ + λ I = L Lᵀ (Cholesky),   y = A⁻¹ (e + J z),
///     δq = W⁻¹ Jᵀ y − z.
///
/// Note J (I − J# J) = λ A⁻¹ J: exactly 0 for λ = 0, of order λ/σ² otherwise.
///
/// Limits. Position limits q_lo ≤ q ≤ q_hi and velocity limits |q̇| ≤ v_max are never exceeded:
/// every component of the step stays in the box  lo_i = max(q_lo,i − q_i, −v_max,i Δt),
/// hi_i = min(q_hi,i − q_i, v_max,i Δt). Without wrecking the tasks, in this order:
///  1. Prevention: a joint-limit cost (JointLimitCost) in H pushes joints away from their
///     limits through the null space, so in normal operation nothing below is active.
///  2. Velocity scaling: if the unconstrained step needs more than v_max,k for some joint, the
///     whole step (task and null-space parts) is scaled by s = min_k v_max,k Δt / |δq_k| < 1,
///     so the tasks keep their direction and only slow down (the attractor reference runs
///     ahead; the feedback catches up later).
///  3. Saturation: if the scaled step still leaves the box (only near a position limit, or when
///     the re-solve below hands motion to a joint at its speed limit), the step solves
///         min F(δq) = |J δq − s e|² + λ |δq + s z|²_W   over the box
///     (F's unconstrained minimiser is exactly the scaled eq. (4) step) by a primal active-set
///     method (bounded-variable least squares): joints that block are fixed at their bound b_i,
///     their column is removed from the weighting (W⁻¹_ii = 0) and the others are solved again
///     with the feedback s·e − J b, so the other joints take over the blocked joints' share of
///     the task; a fixed joint whose multiplier shows that F decreases by moving it back inside
///     is released. The iterate never leaves the box; at most 3 nq + 3 rounds.
///  4. A final clamp into the box, a safety net that is inactive unless rounding leaves
///     something outside (num_clamped counts it, and the round limit being hit).
/// q must be inside its limits on entry (Solve throws InputError otherwise, with 1e-9 slack).
///
/// For backpropagation through a rollout, everything of the last Solve is exposed: the Cholesky
/// factor L, y, the effective W⁻¹ (0 for saturated joints), z, the scale s and its joint, the
/// saturation state and the bound of every saturated joint. Away from switches (s = 1 or a
/// fixed argmax k, a fixed saturated set), the step is a smooth function of (q, e), and these
/// quantities give its derivative.
#include "model/kinematics.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <limits>

namespace motif {

struct IkOptions {
  double damping = 1e-4;        ///< λ ≥ 0, in the units of J W⁻¹ Jᵀ
  double null_space_gain = 1.0; ///< α ≥ 0 (1/s)
  Eigen::VectorXd weights;      ///< W diagonal, size nq, entries > 0; empty: all 1
  bool position_limits = true;  ///< enforce q_lo ≤ q ≤ q_hi (continuous joints have none)
  bool velocity_limits = true;  ///< enforce |q̇| ≤ v_max
  /// v_max for joints whose model gives none (velocity 0); infinity: unlimited.
  double default_velocity_limit = std::numeric_limits<double>::infinity();
};

/// Saturation state of a joint after Solve.
enum class Saturation : signed char {
  kFree = 0,
  kLowerPosition = -1,  ///< fixed at q_lo (step q_lo − q)
  kUpperPosition = 1,   ///< fixed at q_hi
  kLowerVelocity = -2,  ///< fixed at −v_max Δt
  kUpperVelocity = 2,   ///< fixed at +v_max Δt
};

class IkSolver {
 public:
  /// Reads limits from the model. Throws InputError for bad options (weights of the wrong
  /// size or not > 0, negative damping or gain).
  explicit IkSolver(const Model& model, const IkOptions& options = {});

  /// Sizes the buffers for m task rows. Allocates; Solve does not (for the same m).
  void Resize(int m);
  int rows() const { return m_; }
  int nq() const { return n_; }
  const IkOptions& options() const { return options_; }

  /// One step: writes δq (size nq). J is m × nq, e size m, dH_dq size nq, dt > 0.
  /// Throws InputError on size mismatches, dt ≤ 0, or q outside its limits.
  void Solve(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::MatrixXd>& J,
             const Eigen::Ref<const Eigen::VectorXd>& e, const Eigen::Ref<const Eigen::VectorXd>& dH_dq, double dt,
             Eigen::Ref<Eigen::VectorXd> dq);

  // ---- quantities of the last Solve (for diagnostics and adjoints)
  /// Lower Cholesky factor L of A = J W⁻¹ Jᵀ + λI (with the final effective W⁻¹).
  Eigen::TriangularView<const Eigen::MatrixXd, Eigen::Lower> cholesky() const;
  const Eigen::LLT<Eigen::MatrixXd, Eigen::Lower>& llt() const { return llt_; }
  /// y = A⁻¹ (s e − J b + J z) (m).
  const Eigen::VectorXd& y() const { return y_; }
  /// Effective W⁻¹ diagonal (nq): the weights' inverse, 0 for saturated joints.
  const Eigen::VectorXd& winv() const { return winv_eff_; }
  /// z = s α Δt W⁻¹_eff ∂Hᵀ (nq).
  const Eigen::VectorXd& z() const { return z_; }
  /// Velocity scale s ∈ (0, 1] and the joint that set it (−1 if s = 1).
  double scale() const { return scale_; }
  int scale_joint() const { return scale_joint_; }
  /// Saturation of every joint, and b (the fixed step of saturated joints, 0 for free ones).
  const Eigen::Matrix<signed char, Eigen::Dynamic, 1>& saturation() const { return saturation_; }
  const Eigen::VectorXd& saturated_step() const { return b_; }
  int num_saturated() const { return num_saturated_; }
  /// Joints moved by the final clamp, plus 1 if the active set hit its round limit (both 0
  /// in normal operation).
  int num_clamped() const { return num_clamped_; }
  /// Lower and upper bound of every step component (the box in the header).
  const Eigen::VectorXd& step_lower() const { return lo_; }
  const Eigen::VectorXd& step_upper() const { return hi_; }

  /// J# = W⁻¹_eff Jᵀ A⁻¹ (nq × m) for the last Solve's J and factorisation (allocates via the
  /// caller's matrix; for tests and diagnostics, not the hot path).
  void PseudoInverse(const Eigen::Ref<const Eigen::MatrixXd>& J, Eigen::Ref<Eigen::MatrixXd> Jpinv) const;

  /// Position and velocity limits used (continuous joints: ±inf position).
  const Eigen::VectorXd& lower() const { return q_lo_; }
  const Eigen::VectorXd& upper() const { return q_hi_; }
  const Eigen::VectorXd& velocity_limit() const { return v_max_; }

 private:
  // Solves with the current winv_eff_ and b_ for task feedback s·e: writes dq.
  void SolveFree(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::VectorXd>& e,
                 const Eigen::Ref<const Eigen::VectorXd>& dH_dq, double alpha, Eigen::Ref<Eigen::VectorXd> dq);

  IkOptions options_;
  int n_ = 0, m_ = 0;
  Eigen::VectorXd winv_, q_lo_, q_hi_, v_max_;
  // workspace
  Eigen::VectorXd winv_eff_, z_, b_, lo_, hi_, y_, rhs_, e_scaled_, x_;
  Eigen::MatrixXd JW_, A_;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt_;
  Eigen::Matrix<signed char, Eigen::Dynamic, 1> saturation_;
  double scale_ = 1.0;
  int scale_joint_ = -1, num_saturated_ = 0, num_clamped_ = 0;
};

}  // namespace motif
