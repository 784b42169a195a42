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

JointLimitCost::JointLimitCost(const Model& model, double band, double weight)
    : residual_(model, band > 0.0 && band <= 0.5
                           ? band
                           : throw InputError("joint limit cost: band must be in (0, 0.5], got " + std::to_string(band))),
      weight_(weight) {
  if (!(weight >= 0.0) || !std::isfinite(weight))
    throw InputError("joint limit cost: weight must be >= 0, got " + std::to_string(weight));
}

void JointLimitCost::Exclude(int coordinate) {
  if (coordinate < 0 || coordinate >= residual_.nq())
    throw InputError("joint limit cost: coordinate " + std::to_string(coordinate) + " out of range [0, " +
                     std::to_string(residual_.nq()) + ")");
  residual_.Exclude(coordinate);
}

double JointLimitCost::DoEvaluate(const Model&, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) {
  // The residual adds into a VectorXd; the controller's gradient is one.
  grad_.setZero(residual_.nq());
  const double H = residual_.Barrier(data.q, weight_, &grad_);
  gradient += grad_;
  return weight_ * H;
}

void JointLimitCost::AddHessianTimes(const Model& model, const Data& data, const Eigen::Ref<const Eigen::VectorXd>& v,
                                     Eigen::Ref<Eigen::VectorXd> out) const {
  if (v.size() != model.nq() || out.size() != model.nq())
    throw InputError("joint limit cost Hessian: expected vectors of size " + std::to_string(model.nq()));
  residual_.AddBarrierHessianTimes(data.q, weight_, v, out);
}
bool JointLimitCost::AddHessianDiagonal(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> diag) const {
  if (diag.size() != model.nq())
    throw InputError("joint limit cost Hessian: expected a diagonal of size " + std::to_string(model.nq()));
  residual_.AddBarrierHessianDiagonal(data.q, weight_, diag);
  return true;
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
