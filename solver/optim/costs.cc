#include "solver/optim/costs.h"

#include "model/error.h"
#include "solver/optim/activation.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace motif::opt {
namespace {

void CheckTask(const TaskStack& task, int dim, const char* term) {
  if (task.dim() != dim)
    throw InputError(std::string(term) + ": the task has " + std::to_string(task.dim()) + " components, expected " +
                     std::to_string(dim));
}

}  // namespace

const std::vector<std::string>& CostTermNames() {
  static const std::vector<std::string> names{"imitation", "final_target", "collision", "joint_limits", "smoothness"};
  return names;
}

// ---------------------------------------------------------------- least-squares form

namespace {
// The top-left rows × cols of a buffer that only grows (the sensitivities' column count
// changes along a rollout: RolloutSensitivity::active_columns, 0 at the first state). It
// keeps at least one row and column, so that blocks of it, even empty ones, point into memory.
Eigen::Block<Eigen::MatrixXd> Grown(Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols) {
  if (m.rows() < std::max<Eigen::Index>(rows, 1) || m.cols() < std::max<Eigen::Index>(cols, 1))
    m.resize(std::max<Eigen::Index>({rows, m.rows(), 1}), std::max<Eigen::Index>({cols, m.cols(), 1}));
  return m.topLeftCorner(rows, cols);
}
}  // namespace

void Roots::Reset(int rows, int P) {
  count = 0;
  cols = P;
  if (static_cast<int>(index.size()) < rows) index.resize(rows);
  if (rho.size() < rows) rho.resize(rows);
  Grown(D, rows, P);
}

Eigen::Block<Eigen::MatrixXd> Roots::Add(int k, double rho_k) {
  index[count] = k;
  rho[count] = rho_k;
  return D.block(count++, 0, 1, cols);
}

double StateTerm::EvaluateRoots(const State&, Eigen::VectorXd*, const Eigen::Ref<const Eigen::MatrixXd>&, Roots&) {
  throw std::logic_error("cost term '" + name() + "' has no least-squares form");
}

void TrajectoryTerm::StepRoots(const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Ref<const Eigen::VectorXd>&,
                               double, const Eigen::Ref<const Eigen::MatrixXd>&,
                               const Eigen::Ref<const Eigen::MatrixXd>&, Roots&) {
  throw std::logic_error("cost term '" + name() + "' has no least-squares form");
}

// ---------------------------------------------------------------- statistics

void TaskStatistics::At(double s, Eigen::Ref<Eigen::VectorXd> mu, Eigen::Ref<Eigen::MatrixXd> sigma) const {
  const int n = static_cast<int>(time.size());
  if (n < 1 || mean.rows() != n || static_cast<int>(covariance.size()) != n)
    throw InputError("task statistics: expected N times, N×d means and N covariances (N ≥ 1)");
  if (s <= time.front() || n == 1) {
    mu = mean.row(0).transpose();
    sigma = covariance.front();
    return;
  }
  if (s >= time.back()) {
    mu = mean.row(n - 1).transpose();
    sigma = covariance.back();
    return;
  }
  int k = 0;
  while (k + 1 < n && time[k + 1] < s) ++k;
  const double span = time[k + 1] - time[k];
  const double a = span > 0 ? (s - time[k]) / span : 0.0;
  mu = (1 - a) * mean.row(k).transpose() + a * mean.row(k + 1).transpose();
  if (!wrap.empty())
    for (int j = 0; j < dim(); ++j)
      if (wrap[j]) mu[j] = mean(k, j) + a * WrapAngle(mean(k + 1, j) - mean(k, j));
  sigma = (1 - a) * covariance[k] + a * covariance[k + 1];
}

// ---------------------------------------------------------------- imitation

ImitationTerm::ImitationTerm(TaskStack task, TaskStatistics stats, double min_variance)
    : residual_((CheckTask(task, stats.dim(), "imitation"),
                 !stats.wrap.empty() && static_cast<int>(stats.wrap.size()) != stats.dim()
                     ? throw InputError("imitation: wrap flags must match the task dimension")
                     : std::move(task)),
                stats.wrap),
      stats_(std::move(stats)),
      min_variance_(min_variance) {
  if (!(min_variance_ >= 0)) throw InputError("imitation: min_variance must be >= 0");
}

void ImitationTerm::Prepare(int T) {
  const int d = stats_.dim();
  mu_.assign(T + 1, Eigen::VectorXd(d));
  precision_.assign(T + 1, Eigen::MatrixXd(d, d));
  root_.assign(T + 1, Eigen::MatrixXd(d, d));
  d2_.assign(T + 1, 0.0);
  Eigen::MatrixXd sigma(d, d);
  for (int t = 0; t <= T; ++t) {
    stats_.At(T > 0 ? static_cast<double>(t) / T : 1.0, mu_[t], sigma);
    sigma += min_variance_ * Eigen::MatrixXd::Identity(d, d);
    Eigen::LLT<Eigen::MatrixXd> llt(sigma);
    if (llt.info() != Eigen::Success)
      throw InputError("imitation: covariance at step " + std::to_string(t) + " is not positive definite");
    precision_[t] = llt.solve(Eigen::MatrixXd::Identity(d, d));
    Eigen::LLT<Eigen::MatrixXd> root(precision_[t]);
    if (root.info() != Eigen::Success)
      throw InputError("imitation: precision at step " + std::to_string(t) + " is not positive definite");
    root_[t] = root.matrixU();
  }
  Pr_.setZero(d);
  prepared_T_ = T;
}

double ImitationTerm::Evaluate(const State& s, Eigen::VectorXd* grad) {
  if (s.T != prepared_T_) Prepare(s.T);
  residual_.Compute(s, mu_[s.t], grad != nullptr);
  const Eigen::VectorXd& r = residual_.value();
  const double scale = 1.0 / (s.T + 1);
  // Weighted quadratic activation a(r) = rᵀ P r, ∂a/∂r = 2 P r.
  Pr_.noalias() = precision_[s.t] * r;
  const double d2 = r.dot(Pr_);
  d2_[s.t] = d2;
  if (grad) grad->noalias() += (2.0 * scale) * (residual_.jacobian().transpose() * Pr_);
  return scale * d2;
}

double ImitationTerm::EvaluateRoots(const State& s, Eigen::VectorXd* grad, const Eigen::Ref<const Eigen::MatrixXd>& S,
                                    Roots& roots) {
  if (s.T != prepared_T_) Prepare(s.T);
  residual_.Compute(s, mu_[s.t], true);
  const Eigen::VectorXd& r = residual_.value();
  const double scale = 1.0 / (s.T + 1);
  Pr_.noalias() = precision_[s.t] * r;
  const double d2 = r.dot(Pr_);
  d2_[s.t] = d2;
  if (grad) grad->noalias() += (2.0 * scale) * (residual_.jacobian().transpose() * Pr_);
  const int d = static_cast<int>(r.size());
  const double root_scale = std::sqrt(scale);
  auto JS = Grown(JS_, d, S.cols());
  JS.noalias() = residual_.jacobian() * S;
  roots.Reset(d, static_cast<int>(S.cols()));
  const Eigen::MatrixXd& U = root_[s.t];
  for (int i = 0; i < d; ++i) {
    // Row i of U (upper triangular): columns i … d−1.
    const double rho = root_scale * U.row(i).tail(d - i).dot(r.tail(d - i));
    roots.Add(i, rho).noalias() = root_scale * (U.row(i).tail(d - i) * JS.bottomRows(d - i));
  }
  return scale * d2;
}

// ---------------------------------------------------------------- final target

FinalTargetTerm::FinalTargetTerm(TaskStack task, Eigen::VectorXd target, Eigen::VectorXd sigma, std::vector<bool> wrap)
    : residual_((CheckTask(task, static_cast<int>(target.size()), "final target"), std::move(task)), std::move(wrap)),
      target_(std::move(target)) {
  if (sigma.size() != target_.size() || !(sigma.array() > 0).all() || !target_.allFinite())
    throw InputError("final target: expected finite targets and one positive tolerance per component");
  precision_ = sigma.array().square().inverse().matrix();
  Pr_.setZero(target_.size());
}

double FinalTargetTerm::Evaluate(const State& s, Eigen::VectorXd* grad) {
  if (s.t != s.T) return 0.0;
  residual_.Compute(s, target_, grad != nullptr);
  const Eigen::VectorXd& r = residual_.value();
  Pr_ = precision_.cwiseProduct(r);
  if (grad) grad->noalias() += 2.0 * (residual_.jacobian().transpose() * Pr_);
  return r.dot(Pr_);
}

double FinalTargetTerm::EvaluateRoots(const State& s, Eigen::VectorXd* grad,
                                      const Eigen::Ref<const Eigen::MatrixXd>& S, Roots& roots) {
  roots.Reset(static_cast<int>(target_.size()), static_cast<int>(S.cols()));
  if (s.t != s.T) return 0.0;
  residual_.Compute(s, target_, true);
  const Eigen::VectorXd& r = residual_.value();
  Pr_ = precision_.cwiseProduct(r);
  if (grad) grad->noalias() += 2.0 * (residual_.jacobian().transpose() * Pr_);
  auto JS = Grown(JS_, r.size(), S.cols());
  JS.noalias() = residual_.jacobian() * S;
  for (int i = 0; i < r.size(); ++i) {
    const double w = std::sqrt(precision_[i]);
    roots.Add(i, w * r[i]) = w * JS.row(i);
  }
  return r.dot(Pr_);
}

// ---------------------------------------------------------------- collision

CollisionTerm::CollisionTerm(std::shared_ptr<const CollisionModel> cmodel, std::vector<int> pairs, double margin)
    : residual_(std::move(cmodel), std::move(pairs),
                margin > 0 ? margin : throw InputError("collision cost: margin must be > 0")) {}

double CollisionTerm::Evaluate(const State& s, Eigen::VectorXd* grad) {
  residual_.Compute(s.model, s.data, s.t);
  const double margin = residual_.cutoff();
  double H = 0.0;
  for (int k = 0; k < residual_.size(); ++k) {
    const PairDistance& r = residual_.result(k);
    if (!r.exact || r.distance >= margin) continue;
    const ScalarActivation h = BarrierOfScaled(r.distance, margin);
    H += h.value;
    if (grad) residual_.AddRowTimes(s.model, s.data, k, s.dt * h.d1, *grad);
  }
  return s.dt * H;
}

double CollisionTerm::EvaluateRoots(const State& s, Eigen::VectorXd* grad, const Eigen::Ref<const Eigen::MatrixXd>& S,
                                    Roots& roots) {
  residual_.Compute(s.model, s.data, s.t);
  const double margin = residual_.cutoff();
  const double sqrt_dt = std::sqrt(s.dt);
  roots.Reset(residual_.size(), static_cast<int>(S.cols()));
  if (row_.size() != s.model.nq()) row_.setZero(s.model.nq());
  double H = 0.0;
  for (int k = 0; k < residual_.size(); ++k) {
    const PairDistance& r = residual_.result(k);
    if (!r.exact || r.distance >= margin) continue;
    const ScalarActivation h = BarrierOfScaled(r.distance, margin);
    H += h.value;
    if (grad) residual_.AddRowTimes(s.model, s.data, k, s.dt * h.d1, *grad);
    const BarrierRoot root = CubicBarrierRoot(r.distance / margin);
    // row_ = ∂ρ_k/∂q (built in the zeroed buffer, then cleared again).
    residual_.AddRowTimes(s.model, s.data, k, sqrt_dt * root.d1 / margin, row_);
    roots.Add(k, sqrt_dt * root.rho).noalias() = row_.transpose() * S;
    row_.setZero();
  }
  return s.dt * H;
}

// ---------------------------------------------------------------- joint limits

JointLimitTerm::JointLimitTerm(const Model& model, double margin_fraction)
    : residual_(model, margin_fraction > 0 && margin_fraction <= 0.5
                           ? margin_fraction
                           : throw InputError("joint limit cost: margin fraction must be in (0, 0.5]")) {}

double JointLimitTerm::Evaluate(const State& s, Eigen::VectorXd* grad) {
  return s.dt * residual_.Barrier(s.data.q, s.dt, grad);
}

double JointLimitTerm::EvaluateRoots(const State& s, Eigen::VectorXd* grad, const Eigen::Ref<const Eigen::MatrixXd>& S,
                                     Roots& roots) {
  const Eigen::VectorXd& q = s.data.q;
  const double value = s.dt * residual_.Barrier(q, s.dt, grad);
  const double sqrt_dt = std::sqrt(s.dt);
  roots.Reset(2 * residual_.nq(), static_cast<int>(S.cols()));
  for (int i = 0; i < residual_.nq(); ++i) {
    const double m = residual_.band(i);
    if (m == 0.0) continue;
    const double lo = residual_.lower_depth(q, i), hi = residual_.upper_depth(q, i);
    // b(s) = s³ = ρ², ρ = s^{3/2}, ∂ρ/∂s = (3/2) s^{1/2}; ∂s_lo/∂q_i = −1/m, ∂s_hi/∂q_i = +1/m.
    if (lo > 0.0) roots.Add(2 * i, sqrt_dt * lo * std::sqrt(lo)) = (-1.5 * sqrt_dt * std::sqrt(lo) / m) * S.row(i);
    if (hi > 0.0) roots.Add(2 * i + 1, sqrt_dt * hi * std::sqrt(hi)) = (1.5 * sqrt_dt * std::sqrt(hi) / m) * S.row(i);
  }
  return value;
}

// ---------------------------------------------------------------- smoothness

SmoothnessTerm::SmoothnessTerm(Eigen::VectorXd joint_weights) : w_(std::move(joint_weights)) {
  if (!(w_.array() >= 0).all()) throw InputError("smoothness: joint weights must be >= 0");
  dq_.setZero(w_.size());
  wdq_.setZero(w_.size());
}

double SmoothnessTerm::Evaluate(const Eigen::MatrixXd& Q, double dt, Eigen::MatrixXd* G) {
  if (Q.rows() != w_.size()) throw InputError("smoothness: weights do not match the joint count");
  double c = 0.0;
  for (int t = 0; t + 1 < Q.cols(); ++t) {
    dq_ = Q.col(t + 1) - Q.col(t);
    wdq_ = w_.cwiseProduct(dq_);
    c += dq_.dot(wdq_) / dt;
    if (G) {
      G->col(t + 1) += (2.0 / dt) * wdq_;
      G->col(t) -= (2.0 / dt) * wdq_;
    }
  }
  return c;
}

void SmoothnessTerm::StepRoots(const Eigen::Ref<const Eigen::VectorXd>& q_t,
                               const Eigen::Ref<const Eigen::VectorXd>& q_t1, double dt,
                               const Eigen::Ref<const Eigen::MatrixXd>& S_t,
                               const Eigen::Ref<const Eigen::MatrixXd>& S_t1, Roots& roots) {
  if (q_t.size() != w_.size()) throw InputError("smoothness: weights do not match the joint count");
  roots.Reset(static_cast<int>(w_.size()), static_cast<int>(S_t.cols()));
  for (int i = 0; i < w_.size(); ++i) {
    if (w_[i] == 0.0) continue;
    const double c = std::sqrt(w_[i] / dt);
    roots.Add(i, c * (q_t1[i] - q_t[i])) = c * (S_t1.row(i) - S_t.row(i));
  }
}

double JointLimitMargin(const Model& model, const Eigen::MatrixXd& Q) {
  double m = std::numeric_limits<double>::infinity();
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    if (c.type == JointType::kContinuous) continue;
    for (int t = 0; t < Q.cols(); ++t) m = std::min({m, Q(i, t) - c.lower, c.upper - Q(i, t)});
  }
  return m;
}

}  // namespace motif::opt
