#include "solver/optim/residual.h"

#include "model/error.h"
#include "solver/optim/activation.h"

#include <cmath>
#include <limits>
#include <span>

namespace motif::opt {

// ---------------------------------------------------------------- task stack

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

void TaskStack::Value(const Model& model, const Data& data, const LinkedObjects* links, Eigen::VectorXd& x) const {
  if (x.size() != dim_) x.resize(dim_);
  int row = 0;
  for (const auto& t : tasks_) {
    t->Value(model, data, links, x.segment(row, t->dim()));
    row += t->dim();
  }
}

// ---------------------------------------------------------------- task residual

TaskResidual::TaskResidual(TaskStack task, std::vector<bool> wrap) : task_(std::move(task)), wrap_(std::move(wrap)) {
  if (!wrap_.empty() && static_cast<int>(wrap_.size()) != task_.dim())
    throw InputError("task residual: " + std::to_string(wrap_.size()) + " wrap flags for a task of dimension " +
                     std::to_string(task_.dim()));
  x_.setZero(task_.dim());
  r_.setZero(task_.dim());
}

void TaskResidual::Compute(const State& s, const Eigen::Ref<const Eigen::VectorXd>& target, bool with_jacobian) {
  if (with_jacobian)
    task_.Compute(s.model, s.data, s.links, x_, J_);
  else
    task_.Value(s.model, s.data, s.links, x_);
  r_ = x_ - target;
  for (std::size_t k = 0; k < wrap_.size(); ++k)
    if (wrap_[k]) r_[k] = WrapAngle(r_[k]);
}

// ---------------------------------------------------------------- joint limits

JointLimitResidual::JointLimitResidual(const Model& model, double band) {
  if (!(band > 0.0 && band <= 0.5))
    throw InputError("joint limit residual: band must be in (0, 0.5], got " + std::to_string(band));
  const int n = model.nq();
  lower_.setZero(n);
  upper_.setZero(n);
  band_.setZero(n);
  for (int i = 0; i < n; ++i) {
    const Coordinate& c = model.coordinate(i);
    const bool limited =
        c.type != JointType::kContinuous && std::isfinite(c.lower) && std::isfinite(c.upper) && c.upper > c.lower;
    if (!limited) continue;
    lower_[i] = c.lower;
    upper_[i] = c.upper;
    band_[i] = band * (c.upper - c.lower);
  }
}

void JointLimitResidual::Exclude(int coordinate) {
  if (coordinate < 0 || coordinate >= band_.size())
    throw InputError("joint limit residual: coordinate " + std::to_string(coordinate) + " out of range [0, " +
                     std::to_string(band_.size()) + ")");
  band_[coordinate] = 0.0;
}

double JointLimitResidual::Barrier(const Eigen::VectorXd& q, double scale, Eigen::VectorXd* grad) const {
  double H = 0.0;
  for (int i = 0; i < band_.size(); ++i) {
    const double m = band_[i];
    if (m == 0.0) continue;
    const double lo = lower_depth(q, i), hi = upper_depth(q, i);
    H += CubicBarrierOfDepth(lo).value + CubicBarrierOfDepth(hi).value;
    if (!grad) continue;
    // ∂b/∂q_i = −b′(s_lo)/m + b′(s_hi)/m with b′(s) = 3s², multiplied out in the order the
    // null-space cost always used, so the controller's steps stay bit-identical (a rollout
    // with velocity scaling can turn a last-bit difference into another trajectory).
    if (lo > 0.0) (*grad)[i] -= 3.0 * scale * lo * lo / m;
    if (hi > 0.0) (*grad)[i] += 3.0 * scale * hi * hi / m;
  }
  return H;
}

namespace {
// b″(s)/m² = 6s/m² of coordinate i's two barriers, in the same order as the gradient's.
double BarrierCurvature(double lo, double hi, double m, double scale) {
  double h = 0.0;
  if (lo > 0.0) h += 6.0 * scale * lo / (m * m);
  if (hi > 0.0) h += 6.0 * scale * hi / (m * m);
  return h;
}
}  // namespace

void JointLimitResidual::AddBarrierHessianTimes(const Eigen::VectorXd& q, double scale,
                                                const Eigen::Ref<const Eigen::VectorXd>& v,
                                                Eigen::Ref<Eigen::VectorXd> out) const {
  for (int i = 0; i < band_.size(); ++i) {
    const double m = band_[i];
    if (m == 0.0) continue;
    out[i] += BarrierCurvature(lower_depth(q, i), upper_depth(q, i), m, scale) * v[i];
  }
}

void JointLimitResidual::AddBarrierHessianDiagonal(const Eigen::VectorXd& q, double scale,
                                                   Eigen::Ref<Eigen::VectorXd> diag) const {
  for (int i = 0; i < band_.size(); ++i) {
    const double m = band_[i];
    if (m == 0.0) continue;
    diag[i] += BarrierCurvature(lower_depth(q, i), upper_depth(q, i), m, scale);
  }
}

// ---------------------------------------------------------------- distances

DistanceResidual::DistanceResidual(std::shared_ptr<const CollisionModel> cmodel, std::vector<int> pairs, double cutoff)
    : cmodel_(std::move(cmodel)),
      cdata_(cmodel_ ? CollisionData(*cmodel_) : throw InputError("distance residual: no collision model")),
      pairs_(std::move(pairs)),
      cutoff_(cutoff) {
  if (!(cutoff_ > 0.0) || !std::isfinite(cutoff_))
    throw InputError("distance residual: the cutoff (margin) must be a finite number > 0, got " +
                     std::to_string(cutoff_));
  for (int p : pairs_) {
    if (p < 0 || p >= cmodel_->num_pairs())
      throw InputError("distance residual: pair index " + std::to_string(p) + " out of range [0, " +
                       std::to_string(cmodel_->num_pairs()) + ")");
    const CollisionPair& cp = cmodel_->pairs()[p];
    for (int k = cp.first_shape_pair; k < cp.first_shape_pair + cp.num_shape_pairs; ++k) shape_pairs_.push_back(k);
  }
}

void DistanceResidual::Compute(const Model& model, const Data& data) {
  // The model's proximity query fills every shape pair of the given body pairs: exact where
  // the bounding spheres are closer than the cutoff, a bound otherwise. Its returned penalty
  // and (empty) gradient are not used; the activation is applied by the caller.
  cdata_.EndSequence();
  last_t_ = -1;
  ProximityCost(*cmodel_, model, data, cdata_, std::span<const int>(pairs_), cutoff_, unused_);
}

void DistanceResidual::Compute(const Model& model, const Data& data, int t) {
  if (t <= 0 || t != last_t_ + 1 || !cdata_.in_sequence()) cdata_.BeginSequence();
  last_t_ = t;
  ProximityCost(*cmodel_, model, data, cdata_, std::span<const int>(pairs_), cutoff_, unused_);
}

void DistanceResidual::AddRowTimes(const Model& model, const Data& data, int k, double w, Eigen::VectorXd& grad) const {
  const PairDistance& r = result(k);
  const CollisionPair& p = cmodel_->pairs()[cmodel_->shape_pairs()[shape_pairs_[k]].pair];
  AddPointJacobianTransposeTimes(model, data, p.body_b, r.p_WB, r.normal, w, grad);
  AddPointJacobianTransposeTimes(model, data, p.body_a, r.p_WA, r.normal, -w, grad);
}

}  // namespace motif::opt
