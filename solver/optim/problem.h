#pragma once
/// One problem interface that every optimisation backend takes.
///
///   minimise f(x) over x ∈ ℝⁿ subject to lower ≤ x ≤ upper.
///
/// A Problem evaluates the cost and its gradient in one call (there is no "value first, then
/// derivative" ordering to get wrong). Backends (backend.h) only translate between this
/// interface and a library (Ipopt, NLopt); they add nothing to the problem.
///
/// Evaluate() is the checked, non-virtual entry point: it rejects a wrong-sized or
/// non-finite x with InputError, counts evaluations, and reports a non-finite cost or
/// gradient as NonFiniteCost naming the problem and the evaluation (a backend turns that into
/// status "failed": it is the solve that failed, not the input).
///
/// Gradient convention: Evaluate writes ∇f(x) into *grad (resized to n); it is the one place
/// that overwrites, because it is the problem's result. Cost terms below it add (residual.h).
///
/// Second-order model (optional): a problem may also provide a symmetric positive
/// semi-definite model B(x) ≈ ∇²f(x), for example the Gauss–Newton Hessian of a sum of squares
/// (gauss_newton.h). Backends that use it (Ipopt with an exact Hessian, the Levenberg–Marquardt
/// backend) ask for it with EvaluateWithModel, which also returns f and ∇f and counts as one
/// evaluation with gradient.
#include <Eigen/Core>

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace motif::opt {

/// The cost or its gradient came out NaN or infinite at some x: a failed solve, not bad input.
class NonFiniteCost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Problem {
 public:
  virtual ~Problem() = default;

  virtual std::string name() const = 0;
  virtual int num_variables() const = 0;
  /// Bounds (size n each; ±infinity for none). Default: unbounded.
  virtual Eigen::VectorXd lower_bounds() const;
  virtual Eigen::VectorXd upper_bounds() const;

  /// f(x); if grad is non-null also ∇f(x) (resized to n).
  double Evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad);

  /// True if the problem provides a second-order model (EvaluateWithModel).
  virtual bool has_hessian_model() const { return false; }
  /// f(x), ∇f(x) (into *grad, resized to n) and the model B(x) (into *B, n × n, symmetric, both
  /// triangles filled). Checked like Evaluate (InputError for bad x, NonFiniteCost for a
  /// non-finite f, ∇f or B); counts one evaluation, one gradient and one model evaluation.
  /// Throws std::logic_error if the problem has no model.
  double EvaluateWithModel(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Eigen::MatrixXd* B);

  /// Named parts of the cost at x (for reports); default: {"total", f(x)}.
  virtual std::vector<std::pair<std::string, double>> Breakdown(const Eigen::VectorXd& x);

  int evaluations() const { return evaluations_; }
  int gradient_evaluations() const { return gradient_evaluations_; }
  int model_evaluations() const { return model_evaluations_; }
  void ResetCounters() { evaluations_ = gradient_evaluations_ = model_evaluations_ = 0; }

 protected:
  virtual double DoEvaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad) = 0;
  /// Called with grad and B sized n and n × n. Default: throws std::logic_error.
  virtual double DoEvaluateWithModel(const Eigen::VectorXd& x, Eigen::VectorXd& grad, Eigen::MatrixXd& B);

 private:
  void CheckX(const Eigen::VectorXd& x) const;
  int evaluations_ = 0;
  int gradient_evaluations_ = 0;
  int model_evaluations_ = 0;
};

}  // namespace motif::opt
