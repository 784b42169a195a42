#include "solver/optim/problem.h"

#include "model/error.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace motif::opt {

Eigen::VectorXd Problem::lower_bounds() const {
  return Eigen::VectorXd::Constant(num_variables(), -std::numeric_limits<double>::infinity());
}

Eigen::VectorXd Problem::upper_bounds() const {
  return Eigen::VectorXd::Constant(num_variables(), std::numeric_limits<double>::infinity());
}

void Problem::CheckX(const Eigen::VectorXd& x) const {
  if (x.size() != num_variables())
    throw InputError("problem '" + name() + "': x has " + std::to_string(x.size()) + " entries, expected " +
                     std::to_string(num_variables()));
  if (!x.allFinite()) throw InputError("problem '" + name() + "': x contains NaN or infinity");
}

double Problem::EvaluateWithModel(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Eigen::MatrixXd* B) {
  if (!has_hessian_model()) throw std::logic_error("problem '" + name() + "' has no second-order model");
  if (!grad || !B) throw std::logic_error("problem '" + name() + "': EvaluateWithModel needs grad and B");
  CheckX(x);
  ++evaluations_;
  ++gradient_evaluations_;
  ++model_evaluations_;
  const int n = num_variables();
  grad->resize(n);
  B->resize(n, n);
  const double f = DoEvaluateWithModel(x, *grad, *B);
  const std::string at = " (evaluation " + std::to_string(evaluations_) + ")";
  if (!std::isfinite(f)) throw NonFiniteCost("problem '" + name() + "': the cost is not finite" + at);
  if (!grad->allFinite()) throw NonFiniteCost("problem '" + name() + "': the gradient is not finite" + at);
  if (!B->allFinite()) throw NonFiniteCost("problem '" + name() + "': the Hessian model is not finite" + at);
  return f;
}

double Problem::DoEvaluateWithModel(const Eigen::VectorXd&, Eigen::VectorXd&, Eigen::MatrixXd&) {
  throw std::logic_error("problem '" + name() + "' has no second-order model");
}

double Problem::Evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad) {
  CheckX(x);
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
