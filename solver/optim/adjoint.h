#pragma once
/// The gradient of a rollout cost with respect to the via-point targets: one reverse pass over
/// the IK steps and the attractor (backpropagation through time, DESIGN.md "Exact gradients
/// through the rollout").
///
/// Forward step t (ik.h, controller.h), with r = r_{t+1}, nothing saturated and s = 1:
///     e = K Err(r, x(q)),  z = α W⁻¹ ∇H(q),  A = J W⁻¹ Jᵀ + λI,
///     y = A⁻¹ (e + J z),   δq = W⁻¹ Jᵀ y − z,   q_{t+1} = q_t + δq.
/// Reverse, for Λ = ∂C/∂q_{t+1} (the total derivative, future steps included):
///     a = W⁻¹ Λ,  b = A⁻¹ J a,  c = W⁻¹ Jᵀ b,  u = a − c
///     ∂C/∂q_t  = G_t + Λ + J̇(u)ᵀ y − J̇(δq)ᵀ b + K Jᵀ (∂Err/∂x)ᵀ b + α ∇²H (c − a)
///     ∂C/∂r_{t+1} += K (∂Err/∂r)ᵀ b
/// where J̇(v) = Σ_k (∂J/∂q_k) v_k, the derivative of the task Jacobian along v. The identity
/// yᵀ (∂J/∂q_j) u = (J̇(u)ᵀ y)_j holds because every row of J is the gradient of its task value
/// (second derivatives commute). The attractor's reverse pass (AttractorAdjoint) then maps
/// ∂C/∂r to the via-point targets. Everything uses the rollout's per-step record (J, the
/// Cholesky factor of A, y, z, W⁻¹, scale, saturation) and no n × n matrix.
///
/// Limits: a joint saturated in a step (ik.h) is fixed there (W⁻¹_ii = 0) at its bound β_i,
/// which is constant for a velocity bound and β_i = q_lim,i − q_i for a position bound; both
/// are differentiated exactly. A velocity-scaled step δq = s δq⁰ with s = v_max,k Δt / |δq⁰_k|
/// (δq⁰ the first solve with all joints free) is differentiated through s as well, also when
/// joints then saturate: the saturated re-solve uses s·e and s·α, its derivative in s is
/// (δq − δq_β)/s, and the free solve is re-factorised from the recorded J, ∇H and e to carry
/// ds back. Only the switches themselves (a joint starting or stopping to saturate, the
/// scaling joint changing) have no derivative.
///
/// How J̇(v) is computed: in closed form (Task::JacobianDerivative, model/kinematics_derivative.h),
/// at the forward kinematics of q_t done once per step: one pass over the tree for the body
/// velocities along v, then each task's derivative — no extra Jacobian evaluation and no
/// difference step. (Until issue 11 it was central differences of the stacked task Jacobian,
/// four task Jacobian evaluations per step.) tests/model/task_jacobian_test.cc checks every
/// task kind's J̇ against central differences of its J; tests/optim/adjoint_test.cc compares the
/// whole gradient with central differences over the via-points.
#include "solver/optim/movement_problem.h"

namespace motif::opt {

/// What the last reverse pass met.
struct AdjointReport {
  int scaled_steps = 0;
  int saturated_steps = 0;
  int scaled_and_saturated_steps = 0;
};

/// The rollout adjoint as a MovementSetup::adjoint hook. `links` is the linked-object table
/// the controller's tasks use (may be null); `report` (optional) receives what the last call
/// met. The controller's secondary costs must provide Hessian-vector products
/// (SecondaryCost::has_hessian); otherwise the hook throws InputError naming the cost.
RolloutAdjoint RolloutAdjointFunction(const LinkedObjects* links, std::shared_ptr<AdjointReport> report = nullptr);

}  // namespace motif::opt
