#include "solver/optim/costs.h"

#include "model/error.h"

#include <Eigen/Cholesky>

#include <cmath>
#include <limits>

namespace motif::opt {
namespace {

// r = x − μ, with angle components wrapped.
void Residual(const Eigen::VectorXd& x, const Eigen::Ref<const Eigen::VectorXd>& mu, const std::vector<bool>& wrap,
              Eigen::VectorXd& r) {
  r = x - mu;
  for (std::size_t k = 0; k < wrap.size(); ++k)
    if (wrap[k]) r[k] = WrapAngle(r[k]);
}

void CheckTask(const TaskStack& task, int dim, const char* term) {
  if (task.dim() != dim)
    throw InputError(std::string(term) + ": the task has " + std::to_string(task.dim()) + " components, expected " +
                     std::to_string(dim));
}

}  // namespace

TaskStack::TaskStack(std::vector<std::shared_ptr<const Task>> tasks) : tasks_(std::move(tasks)) {
  if (tasks_.empty()) throw InputError("task stack: expected at least one task");
  for (const auto& t : tasks_) {
    if (!t) throw InputError("task stack: null task");
    dim_ += t->dim();
  }
}

void TaskStack::Compute(const Model& model, const Data& data, const LinkedObjects* links, Eigen::VectorXd& x,
                        Eigen::MatrixXd& J) const {
  if (x.size() != dim_) x.resize(dim_);
  if (J.rows() != dim_ || J.cols() != model.nq()) J.resize(dim_, model.nq());
  int row = 0;
  for (const auto& t : tasks_) {
    t->Compute(model, data, links, x.segment(row, t->dim()), J.middleRows(row, t->dim()));
    row += t->dim();
  }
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
    : task_(std::move(task)), stats_(std::move(stats)), min_variance_(min_variance) {
  CheckTask(task_, stats_.dim(), "imitation");
  if (!stats_.wrap.empty() && static_cast<int>(stats_.wrap.size()) != stats_.dim())
    throw InputError("imitation: wrap flags must match the task dimension");
  if (!(min_variance_ >= 0)) throw InputError("imitation: min_variance must be >= 0");
}

void ImitationTerm::Prepare(int T) {
  const int d = stats_.dim();
  mu_.assign(T + 1, Eigen::VectorXd(d));
  precision_.assign(T + 1, Eigen::MatrixXd(d, d));
  d2_.assign(T + 1, 0.0);
  Eigen::MatrixXd sigma(d, d);
  for (int t = 0; t <= T; ++t) {
    stats_.At(T > 0 ? static_cast<double>(t) / T : 1.0, mu_[t], sigma);
    sigma += min_variance_ * Eigen::MatrixXd::Identity(d, d);
    Eigen::LLT<Eigen::MatrixXd> llt(sigma);
    if (llt.info() != Eigen::Success)
      throw InputError("imitation: covariance at step " + std::to_string(t) + " is not positive definite");
    precision_[t] = llt.solve(Eigen::MatrixXd::Identity(d, d));
  }
  x_.resize(d);
  J_.resize(d, 0);
  prepared_T_ = T;
}

double ImitationTerm::Evaluate(const State& s, Eigen::VectorXd* grad) {
  if (s.T != prepared_T_) Prepare(s.T);
  task_.Compute(s.model, s.data, s.links, x_, J_);
  Residual(x_, mu_[s.t], stats_.wrap, r_);
  const double scale = 1.0 / (s.T + 1);
  const Eigen::VectorXd Pr = precision_[s.t] * r_;
  const double d2 = r_.dot(Pr);
  d2_[s.t] = d2;
  if (grad) grad->noalias() += (2.0 * scale) * (J_.transpose() * Pr);
  return scale * d2;
}

// ---------------------------------------------------------------- final target

FinalTargetTerm::FinalTargetTerm(TaskStack task, Eigen::VectorXd target, Eigen::VectorXd sigma, std::vector<bool> wrap)
    : task_(std::move(task)), target_(std::move(target)), wrap_(std::move(wrap)) {
  CheckTask(task_, static_cast<int>(target_.size()), "final target");
  if (sigma.size() != target_.size() || !(sigma.array() > 0).all() || !target_.allFinite())
    throw InputError("final target: expected finite targets and one positive tolerance per component");
  precision_ = sigma.array().square().inverse().matrix();
}

double FinalTargetTerm::Evaluate(const State& s, Eigen::VectorXd* grad) {
  if (s.t != s.T) return 0.0;
  task_.Compute(s.model, s.data, s.links, x_, J_);
  Residual(x_, target_, wrap_, r_);
  const Eigen::VectorXd Pr = precision_.cwiseProduct(r_);
  if (grad) grad->noalias() += 2.0 * (J_.transpose() * Pr);
  return r_.dot(Pr);
}

// ---------------------------------------------------------------- collision

CollisionTerm::CollisionTerm(std::shared_ptr<const CollisionModel> cmodel, std::vector<int> pairs, double margin)
    : cmodel_(std::move(cmodel)), cdata_(*cmodel_), pairs_(std::move(pairs)), margin_(margin) {
  if (!(margin_ > 0)) throw InputError("collision cost: margin must be > 0");
  for (int p : pairs_)
    if (p < 0 || p >= cmodel_->num_pairs()) throw InputError("collision cost: pair index out of range");
}

double CollisionTerm::Evaluate(const State& s, Eigen::VectorXd* grad) {
  if (g_.size() != s.model.nq()) g_.resize(s.model.nq());
  g_.setZero();
  Eigen::VectorXd empty;
  const double H = grad ? ProximityCost(*cmodel_, s.model, s.data, cdata_, pairs_, margin_, g_)
                        : ProximityCost(*cmodel_, s.model, s.data, cdata_, pairs_, margin_, empty);
  if (grad) *grad += s.dt * g_;
  return s.dt * H;
}

// ---------------------------------------------------------------- joint limits

JointLimitTerm::JointLimitTerm(const Model& model, double margin_fraction)
    : lower_(model.lower_limits()), upper_(model.upper_limits()), margin_(model.nq()) {
  if (!(margin_fraction > 0 && margin_fraction <= 0.5))
    throw InputError("joint limit cost: margin fraction must be in (0, 0.5]");
  for (int i = 0; i < model.nq(); ++i) {
    const bool limited = std::isfinite(lower_[i]) && std::isfinite(upper_[i]) && upper_[i] > lower_[i];
    margin_[i] = limited ? margin_fraction * (upper_[i] - lower_[i]) : 0.0;
  }
}

double JointLimitTerm::Evaluate(const State& s, Eigen::VectorXd* grad) {
  const Eigen::VectorXd& q = s.data.q;
  double c = 0.0;
  for (int i = 0; i < q.size(); ++i) {
    if (margin_[i] <= 0) continue;
    const double m = margin_[i];
    const double ul = (q[i] - lower_[i]) / m, uu = (upper_[i] - q[i]) / m;
    if (ul < 1) {
      const double a = 1 - ul;
      c += a * a * a;
      if (grad) (*grad)[i] += s.dt * (-3.0 * a * a / m);
    }
    if (uu < 1) {
      const double a = 1 - uu;
      c += a * a * a;
      if (grad) (*grad)[i] += s.dt * (3.0 * a * a / m);
    }
  }
  return s.dt * c;
}

// ---------------------------------------------------------------- smoothness

SmoothnessTerm::SmoothnessTerm(Eigen::VectorXd joint_weights) : w_(std::move(joint_weights)) {
  if (!(w_.array() >= 0).all()) throw InputError("smoothness: joint weights must be >= 0");
}

double SmoothnessTerm::Evaluate(const Eigen::MatrixXd& Q, double dt, Eigen::MatrixXd* G) {
  if (Q.rows() != w_.size()) throw InputError("smoothness: weights do not match the joint count");
  double c = 0.0;
  for (int t = 0; t + 1 < Q.cols(); ++t) {
    const Eigen::VectorXd dq = Q.col(t + 1) - Q.col(t);
    const Eigen::VectorXd wdq = w_.cwiseProduct(dq);
    c += dq.dot(wdq) / dt;
    if (G) {
      G->col(t + 1) += (2.0 / dt) * wdq;
      G->col(t) -= (2.0 / dt) * wdq;
    }
  }
  return c;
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
