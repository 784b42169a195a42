#include "solver/optim/problem.h"

#include "model/error.h"

#include <cmath>
#include <limits>

namespace motif::opt {

Eigen::VectorXd Problem::lower_bounds() const {
  return Eigen::VectorXd::Constant(num_variables(), -std::numeric_limits<double>::infinity());
}

Eigen::VectorXd Problem::upper_bounds() const {
  return Eigen::VectorXd::Constant(num_variables(), std::numeric_limits<double>::infinity());
}

double Problem::Evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad) {
  if (x.size() != num_variables())
    throw InputError("problem '" + name() + "': x has " + std::to_string(x.size()) + " entries, expected " +
                     std::to_string(num_variables()));
  if (!x.allFinite()) throw InputError("problem '" + name() + "': x contains NaN or infinity");
  ++evaluations_;
  if (grad) {
    ++gradient_evaluations_;
    grad->resize(num_variables());
  }
  const double f = DoEvaluate(x, grad);
  if (!std::isfinite(f))
    throw NonFiniteCost("problem '" + name() + "': the cost is not finite (evaluation " +
                        std::to_string(evaluations_) + ")");
  if (grad && !grad->allFinite())
    throw NonFiniteCost("problem '" + name() + "': the gradient is not finite (evaluation " +
                        std::to_string(evaluations_) + ")");
  return f;
}

std::vector<std::pair<std::string, double>> Problem::Breakdown(const Eigen::VectorXd& x) {
  return {{"total", Evaluate(x, nullptr)}};
}

}  // namespace motif::opt
