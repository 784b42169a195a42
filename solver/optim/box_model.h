#pragma once
/// The minimiser of a damped quadratic model over a box, for the few-variable via-point
/// problem (n ≈ 12, dense): the step of the lm backend and the Ipopt backend's convergence test
/// (backend.h).
///
///   m(p) = gᵀp + ½ pᵀ B p,  minimised over  lo ≤ x + p ≤ hi  with the damped matrix
///   B + μ diag(max(B_ii, floor)) on the free variables.
///
/// Variables held at a bound by a gradient pointing outwards are fixed (p_i = 0); the damped
/// system is solved over the others; a free variable whose step would leave its box is fixed at
/// its bound (p_i = bound − x_i) and the rest are solved again, at most n rounds. The result
/// is the damped model's minimiser on that face of the box rather than a clipped Newton step.
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <vector>

namespace motif::opt {

class BoxModelStep {
 public:
  /// Computes p. `floor` bounds the damping's diagonal from below (Marquardt's scaling with a
  /// floor for variables the model does not see). False when the damped matrix is not positive
  /// definite on the free variables (p is then unusable).
  bool Compute(const Eigen::VectorXd& x, const Eigen::VectorXd& g, const Eigen::MatrixXd& B, const Eigen::VectorXd& lo,
               const Eigen::VectorXd& hi, double mu, double floor, Eigen::VectorXd& p);
  /// −m(p) of the undamped model: the decrease it predicts for the step p.
  static double PredictedDecrease(const Eigen::VectorXd& g, const Eigen::MatrixXd& B, const Eigen::VectorXd& p);

 private:
  std::vector<int> free_;
  std::vector<char> fixed_;
  Eigen::MatrixXd M_;
  Eigen::VectorXd rhs_, pf_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace motif::opt
