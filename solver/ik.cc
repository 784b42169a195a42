#include "solver/ik.h"

#include "model/error.h"

#include <cmath>

namespace motif {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kLimitSlack = 1e-9;  // q may sit this far outside a limit on entry
constexpr double kBoxTolerance = 1e-12;
}  // namespace

IkSolver::IkSolver(const Model& model, const IkOptions& options) : options_(options), n_(model.nq()) {
  if (!(options.damping >= 0.0) || !std::isfinite(options.damping))
    throw InputError("IK options: damping must be >= 0, got " + std::to_string(options.damping));
  if (!(options.null_space_gain >= 0.0) || !std::isfinite(options.null_space_gain))
    throw InputError("IK options: null_space_gain must be >= 0, got " + std::to_string(options.null_space_gain));
  if (!(options.default_velocity_limit > 0.0))
    throw InputError("IK options: default_velocity_limit must be > 0, got " +
                     std::to_string(options.default_velocity_limit));
  if (options.weights.size() != 0 && options.weights.size() != n_)
    throw InputError("IK options: expected " + std::to_string(n_) + " joint weights, got " +
                     std::to_string(options.weights.size()));
  winv_.setOnes(n_);
  q_lo_.setConstant(n_, -kInf);
  q_hi_.setConstant(n_, kInf);
  v_max_.setConstant(n_, kInf);
  for (int i = 0; i < n_; ++i) {
    if (options.weights.size() != 0) {
      const double w = options.weights[i];
      if (!(w > 0.0) || !std::isfinite(w))
        throw InputError("IK options: weight of joint '" + model.coordinate(i).name + "' must be > 0, got " +
                         std::to_string(w));
      winv_[i] = 1.0 / w;
    }
    const Coordinate& c = model.coordinate(i);
    if (options.position_limits && c.type != JointType::kContinuous) {
      q_lo_[i] = c.lower;
      q_hi_[i] = c.upper;
    }
    if (options.velocity_limits) v_max_[i] = c.velocity > 0.0 ? c.velocity : options.default_velocity_limit;
  }
  winv_eff_ = winv_;
  z_.setZero(n_);
  b_.setZero(n_);
  x_.setZero(n_);
  lo_.setZero(n_);
  hi_.setZero(n_);
  saturation_.setZero(n_);
  Resize(0);
}

void IkSolver::Resize(int m) {
  if (m < 0) throw InputError("IK: number of task rows must be >= 0, got " + std::to_string(m));
  m_ = m;
  JW_.setZero(m, n_);
  A_.setZero(m, m);
  y_.setZero(m);
  rhs_.setZero(m);
  e_scaled_.setZero(m);
  // compute() sizes the factor and sets its status; assigning LLT(m) first would copy the
  // status that Eigen's sized constructor leaves uninitialised (undefined behaviour).
  llt_.compute(Eigen::MatrixXd::Identity(m, m));
}

Eigen::TriangularView<const Eigen::MatrixXd, Eigen::Lower> IkSolver::cholesky() const { return llt_.matrixL(); }

void IkSolver::SolveFree(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::VectorXd>& e,
                         const Eigen::Ref<const Eigen::VectorXd>& dH_dq, double alpha, Eigen::Ref<Eigen::VectorXd> dq) {
  z_.noalias() = alpha * winv_eff_.cwiseProduct(dH_dq);
  if (m_ == 0) {
    dq = b_ - z_;
    return;
  }
  JW_.noalias() = J * winv_eff_.asDiagonal();
  A_.noalias() = JW_ * J.transpose();
  A_.diagonal().array() += options_.damping;
  // rhs = e + J (z − b); dq is scratch here.
  dq = z_ - b_;
  rhs_ = e;
  rhs_.noalias() += J * dq;
  llt_.compute(A_);
  if (llt_.info() != Eigen::Success) {
    // λ = 0 with a rank-deficient J: regularise just enough to factorise.
    A_.diagonal().array() += 1e-12 * (1.0 + A_.diagonal().cwiseAbs().maxCoeff());
    llt_.compute(A_);
  }
  y_ = rhs_;
  llt_.solveInPlace(y_);
  dq.noalias() = JW_.transpose() * y_;
  dq += b_ - z_;
}

void IkSolver::Solve(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::MatrixXd>& J,
                     const Eigen::Ref<const Eigen::VectorXd>& e, const Eigen::Ref<const Eigen::VectorXd>& dH_dq,
                     double dt, Eigen::Ref<Eigen::VectorXd> dq) {
  if (q.size() != n_ || J.rows() != m_ || J.cols() != n_ || e.size() != m_ || dH_dq.size() != n_ || dq.size() != n_)
    throw InputError("IK step: expected q, dH/dq, dq of size " + std::to_string(n_) + ", J of " + std::to_string(m_) +
                     "x" + std::to_string(n_) + " and e of size " + std::to_string(m_) + "; got " +
                     std::to_string(q.size()) + ", " + std::to_string(dH_dq.size()) + ", " + std::to_string(dq.size()) +
                     ", " + std::to_string(J.rows()) + "x" + std::to_string(J.cols()) + ", " + std::to_string(e.size()));
  if (!(dt > 0.0) || !std::isfinite(dt)) throw InputError("IK step: dt must be > 0, got " + std::to_string(dt));

  // The step box.
  for (int i = 0; i < n_; ++i) {
    if (q[i] < q_lo_[i] - kLimitSlack || q[i] > q_hi_[i] + kLimitSlack || !std::isfinite(q[i]))
      throw InputError("IK step: joint " + std::to_string(i) + " at " + std::to_string(q[i]) + " is outside [" +
                       std::to_string(q_lo_[i]) + ", " + std::to_string(q_hi_[i]) + "]");
    const double v = v_max_[i] * dt;
    lo_[i] = std::max(q_lo_[i] - q[i], -v);
    hi_[i] = std::max(std::min(q_hi_[i] - q[i], v), lo_[i]);
  }

  winv_eff_ = winv_;
  b_.setZero();
  saturation_.setZero();
  num_saturated_ = 0;
  num_clamped_ = 0;
  scale_ = 1.0;
  scale_joint_ = -1;
  const double alpha = options_.null_space_gain * dt;
  SolveFree(J, e, dH_dq, alpha, dq);

  // 2. Velocity scaling of the whole step (the step is linear in (e, z)).
  for (int i = 0; i < n_; ++i) {
    const double v = v_max_[i] * dt;
    const double a = std::abs(dq[i]);
    if (a > v && v / a < scale_) {
      scale_ = v / a;
      scale_joint_ = i;
    }
  }
  if (scale_ < 1.0) {
    dq *= scale_;
    y_ *= scale_;
    z_ *= scale_;
  }

  // 3. Saturation: a primal active-set method (bounded-variable least squares) for
  //    min F(δq) = |J δq − s e|² + λ |δq + s z₀|²_W  over the box,  z₀ = α Δt W⁻¹ ∂Hᵀ,
  // whose unconstrained minimum is the (scaled) step of eq. (4), now in dq. Fixed joints sit
  // at a bound (W⁻¹_ii = 0, step b_i); the iterate x stays inside the box: it moves towards
  // the minimiser over the free joints until a joint blocks (which is then fixed), and a
  // fixed joint whose multiplier says F decreases inside the box is released again.
  bool inside = true;
  for (int i = 0; i < n_; ++i)
    if (dq[i] < lo_[i] - kBoxTolerance || dq[i] > hi_[i] + kBoxTolerance) inside = false;
  if (!inside) {
    const double tol = 1e-12;
    e_scaled_ = scale_ * e;
    x_.setZero();  // feasible: q is inside its limits
    bool converged = false;
    for (int round = 0; round < 3 * n_ + 3; ++round) {
      // Move from x towards the current minimiser (dq) as far as the box allows.
      double tau = 1.0;
      int block = -1;
      for (int i = 0; i < n_; ++i) {
        if (saturation_[i] != 0) continue;
        const double d = dq[i] - x_[i];
        double t = 1.0;
        if (dq[i] > hi_[i] + kBoxTolerance && d > 0.0) t = (hi_[i] - x_[i]) / d;
        if (dq[i] < lo_[i] - kBoxTolerance && d < 0.0) t = (lo_[i] - x_[i]) / d;
        if (t < tau) tau = t, block = i;
      }
      tau = std::max(tau, 0.0);
      bool changed = false;
      if (block >= 0) {
        for (int i = 0; i < n_; ++i) {
          if (saturation_[i] != 0) continue;
          x_[i] += tau * (dq[i] - x_[i]);
          // Fix the blocking joint, and any other the move put on a bound it was heading past.
          if (dq[i] > hi_[i] + kBoxTolerance && (i == block || x_[i] >= hi_[i] - kBoxTolerance)) {
            const bool position = q_hi_[i] - q[i] <= v_max_[i] * dt;
            saturation_[i] =
                static_cast<signed char>(position ? Saturation::kUpperPosition : Saturation::kUpperVelocity);
          } else if (dq[i] < lo_[i] - kBoxTolerance && (i == block || x_[i] <= lo_[i] + kBoxTolerance)) {
            const bool position = q_lo_[i] - q[i] >= -v_max_[i] * dt;
            saturation_[i] =
                static_cast<signed char>(position ? Saturation::kLowerPosition : Saturation::kLowerVelocity);
          } else {
            continue;
          }
          b_[i] = x_[i] = saturation_[i] > 0 ? hi_[i] : lo_[i];
          winv_eff_[i] = 0.0;
          ++num_saturated_;
          changed = true;
        }
      } else {
        x_ = dq;  // the minimiser is inside the box: check the fixed joints' multipliers
        if (num_saturated_ > 0) {
          // ½ ∂F/∂δq_i = J_iᵀ (J x − s e) + λ (W_i b_i + s α Δt ∂H/∂q_i).
          rhs_.noalias() = J * x_;
          rhs_ -= e_scaled_;
          int worst = -1;
          double worst_g = tol;
          for (int i = 0; i < n_; ++i) {
            if (saturation_[i] == 0) continue;
            const double g = J.col(i).dot(rhs_) + options_.damping * (b_[i] / winv_[i] + scale_ * alpha * dH_dq[i]);
            const double wrong = saturation_[i] > 0 ? g : -g;  // > 0: F decreases moving back inside
            if (wrong > worst_g) {
              worst_g = wrong;
              worst = i;
            }
          }
          if (worst >= 0) {
            saturation_[worst] = 0;
            b_[worst] = 0.0;
            winv_eff_[worst] = winv_[worst];
            --num_saturated_;
            changed = true;
          }
        }
        if (!changed) {
          converged = true;
          break;
        }
      }
      if (changed) SolveFree(J, e_scaled_, dH_dq, scale_ * alpha, dq);
    }
    if (!converged) ++num_clamped_;  // x is inside the box but not the minimiser
    dq = x_;
  }

  // 4. Safety net.
  for (int i = 0; i < n_; ++i) {
    const double c = std::min(std::max(dq[i], lo_[i]), hi_[i]);
    if (std::abs(c - dq[i]) > kBoxTolerance) ++num_clamped_;
    dq[i] = c;
  }
}

void IkSolver::PseudoInverse(const Eigen::Ref<const Eigen::MatrixXd>& J, Eigen::Ref<Eigen::MatrixXd> Jpinv) const {
  if (J.rows() != m_ || J.cols() != n_ || Jpinv.rows() != n_ || Jpinv.cols() != m_)
    throw InputError("IK pseudo-inverse: expected J of " + std::to_string(m_) + "x" + std::to_string(n_) +
                     " and J# of " + std::to_string(n_) + "x" + std::to_string(m_));
  const Eigen::MatrixXd JW = J * winv_eff_.asDiagonal();
  Jpinv = llt_.solve(JW).transpose();
}

}  // namespace motif
