#pragma once
/// Secondary objectives H(q) for the null space of the IK step (paper eq. (4)).
///
/// A SecondaryCost evaluates H and its gradient ∂H/∂q (size nq) in one call, at the state
/// held by a Data filled by ForwardKinematics. Costs are pluggable: the controller sums any
/// number of them (joint limits here, collision proximity in collision_cost.h). A cost that
/// is twice continuously differentiable can offer Hessian-vector products, which an adjoint
/// (backpropagation through the rollout) needs when the cost acts inside an optimised rollout.
///
/// The costs here are activation ∘ residual like the optimiser's terms and share their
/// residuals and the one cubic barrier (solver/optim/residual.h, activation.h). Gradient
/// convention (the same everywhere): the gradient is added (+=) to caller-owned storage of
/// size nq; it is never overwritten. The null-space step always needs it, so here it is a
/// reference rather than an optional pointer.
#include "model/kinematics.h"
#include "solver/optim/residual.h"

#include <Eigen/Core>

#include <memory>

namespace motif {

class SecondaryCost {
 public:
  virtual ~SecondaryCost() = default;
  virtual const char* name() const = 0;
  /// An independent copy (same parameters, its own buffers): what Controller::Clone uses.
  virtual std::unique_ptr<SecondaryCost> Clone() const = 0;
  /// Called by Controller::ChangeBodySchema after the controller's Model changed (a body
  /// re-hung; same bodies and coordinates) at configuration q. Default: nothing to update.
  virtual void OnBodySchemaChange(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q) {
    (void)model;
    (void)q;
  }

  /// H at data.q; adds ∂H/∂q to `gradient` (size nq). `data` must come from
  /// ForwardKinematics(model, data, q) for this model. Throws InputError on a size mismatch.
  double Evaluate(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient);

  /// True if H is C² and AddHessianTimes is implemented.
  virtual bool has_hessian() const { return false; }
  /// out += ∇²H(data.q) v. The default throws std::logic_error (no Hessian).
  virtual void AddHessianTimes(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& v,
                               Eigen::Ref<Eigen::VectorXd> out) const;
  /// For a diagonal ∇²H (each coordinate's cost alone): adds its diagonal at data.q to `diag`
  /// and returns true, so that ∇²H times many vectors is one pass. The default returns false
  /// and adds nothing.
  virtual bool AddHessianDiagonal(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> diag) const {
    (void)model;
    (void)data;
    (void)diag;
    return false;
  }

 protected:
  virtual double DoEvaluate(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) = 0;
};

/// Joint-limit avoidance, zero in the middle of every range and C² everywhere: the cubic
/// barrier of the joint-limit residual (opt::JointLimitResidual, the same as the optimiser's
/// joint-limit term),
///
///     H = w Σ_i b(u_lo,i) + b(u_hi,i),   u_lo,i = (q_i − q_lo,i)/b_i,  u_hi,i = (q_hi,i − q_i)/b_i,
///     b(u) = (1 − u)³ for u < 1, else 0
///
/// with the band b_i = band · (q_hi,i − q_lo,i): the cost starts b_i inside a limit and is w at
/// the limit. ∂H/∂q_i = w (b′(u_lo) − b′(u_hi))/b_i, ∂²H/∂q_i² = w (b″(u_lo) + b″(u_hi))/b_i²
/// (diagonal Hessian). Continuous joints, and joints listed as excluded, have no cost.
class JointLimitCost final : public SecondaryCost {
 public:
  /// band in (0, 0.5]; weight ≥ 0. Throws InputError otherwise.
  explicit JointLimitCost(const Model& model, double band = 0.1, double weight = 1.0);
  const char* name() const override { return "joint_limits"; }
  std::unique_ptr<SecondaryCost> Clone() const override { return std::make_unique<JointLimitCost>(*this); }
  /// Removes coordinate i from the cost (e.g. a mobile base). Throws InputError if out of range.
  void Exclude(int coordinate);

  bool has_hessian() const override { return true; }
  void AddHessianTimes(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& v,
                       Eigen::Ref<Eigen::VectorXd> out) const override;
  bool AddHessianDiagonal(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> diag) const override;

  /// Smallest distance to a limit over the limited joints, relative to the range (0: at a
  /// limit, 0.5: every joint centred; negative: outside). Infinity without limited joints.
  static double RelativeMargin(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q);

 protected:
  double DoEvaluate(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) override;

 private:
  opt::JointLimitResidual residual_;
  double weight_;
  Eigen::VectorXd grad_;  // scratch
};

}  // namespace motif
