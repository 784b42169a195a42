#include "solver/secondary_cost.h"

#include "model/error.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace motif {

double SecondaryCost::Evaluate(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) {
  if (gradient.size() != model.nq() || data.q.size() != model.nq())
    throw InputError(std::string("secondary cost '") + name() + "': expected gradient and q of size " +
                     std::to_string(model.nq()) + ", got " + std::to_string(gradient.size()) + " and " +
                     std::to_string(data.q.size()));
  return DoEvaluate(model, data, gradient);
}

void SecondaryCost::AddHessianTimes(const Model&, const Data&, const Eigen::Ref<const Eigen::VectorXd>&,
                                    Eigen::Ref<Eigen::VectorXd>) const {
  throw std::logic_error(std::string("secondary cost '") + name() + "' has no Hessian");
}

namespace {
bool Limited(const Coordinate& c) {
  return c.type != JointType::kContinuous && std::isfinite(c.lower) && std::isfinite(c.upper) && c.upper > c.lower;
}
}  // namespace

JointLimitCost::JointLimitCost(const Model& model, double band, double weight) : weight_(weight) {
  if (!(band > 0.0 && band <= 0.5)) throw InputError("joint limit cost: band must be in (0, 0.5], got " + std::to_string(band));
  if (!(weight >= 0.0) || !std::isfinite(weight))
    throw InputError("joint limit cost: weight must be >= 0, got " + std::to_string(weight));
  const int n = model.nq();
  lower_.setZero(n);
  upper_.setZero(n);
  band_.setZero(n);
  for (int i = 0; i < n; ++i) {
    const Coordinate& c = model.coordinate(i);
    if (!Limited(c)) continue;
    lower_[i] = c.lower;
    upper_[i] = c.upper;
    band_[i] = band * (c.upper - c.lower);
  }
}

void JointLimitCost::Exclude(int coordinate) {
  if (coordinate < 0 || coordinate >= band_.size())
    throw InputError("joint limit cost: coordinate " + std::to_string(coordinate) + " out of range [0, " +
                     std::to_string(band_.size()) + ")");
  band_[coordinate] = 0.0;
}

double JointLimitCost::DoEvaluate(const Model&, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) {
  double H = 0.0;
  const Eigen::VectorXd& q = data.q;
  for (int i = 0; i < band_.size(); ++i) {
    const double b = band_[i];
    if (b == 0.0) continue;
    const double lo = (lower_[i] + b - q[i]) / b;
    const double hi = (q[i] - upper_[i] + b) / b;
    if (lo > 0.0) {
      H += weight_ * lo * lo * lo;
      gradient[i] -= 3.0 * weight_ * lo * lo / b;
    }
    if (hi > 0.0) {
      H += weight_ * hi * hi * hi;
      gradient[i] += 3.0 * weight_ * hi * hi / b;
    }
  }
  return H;
}

void JointLimitCost::AddHessianTimes(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& v,
                                     Eigen::Ref<Eigen::VectorXd> out) const {
  if (v.size() != model.nq() || out.size() != model.nq())
    throw InputError("joint limit cost Hessian: expected vectors of size " + std::to_string(model.nq()));
  const Eigen::VectorXd& q = data.q;
  for (int i = 0; i < band_.size(); ++i) {
    const double b = band_[i];
    if (b == 0.0) continue;
    const double lo = (lower_[i] + b - q[i]) / b;
    const double hi = (q[i] - upper_[i] + b) / b;
    double h = 0.0;
    if (lo > 0.0) h += 6.0 * weight_ * lo / (b * b);
    if (hi > 0.0) h += 6.0 * weight_ * hi / (b * b);
    out[i] += h * v[i];
  }
}

double JointLimitCost::RelativeMargin(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (q.size() != model.nq())
    throw InputError("joint limit margin: expected q of size " + std::to_string(model.nq()) + ", got " +
                     std::to_string(q.size()));
  double margin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    if (!Limited(c)) continue;
    const double range = c.upper - c.lower;
    margin = std::min(margin, std::min(q[i] - c.lower, c.upper - q[i]) / range);
  }
  return margin;
}

}  // namespace motif
