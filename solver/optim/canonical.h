#pragma once
/// Canonical problems that every backend must solve (tests/optim/backends_test.cc runs them
/// all on every backend). Each knows its solution.
#include "solver/optim/problem.h"

#include <memory>
#include <vector>

namespace motif::opt {

struct CanonicalProblem {
  std::unique_ptr<Problem> problem;
  Eigen::VectorXd x0;
  Eigen::VectorXd solution;
  double optimal_cost;
};

/// Rosenbrock f = Σ 100 (x_{i+1} − x_i²)² + (1 − x_i)² in n dimensions, bounds [−2, 2],
/// start (−1.2, 1, −1.2, 1, ...); minimum 0 at (1, ..., 1). Second-order model: the
/// Gauss–Newton Hessian of its sum of squares.
CanonicalProblem Rosenbrock(int n);
/// Weighted quadratic Σ w_i (x_i − c_i)² with its minimum outside the box [−1, 1]ⁿ in some
/// coordinates: the solution is clamp(c) with active bounds. Second-order model: its Hessian.
CanonicalProblem BoundedQuadratic();
/// All of the above.
std::vector<CanonicalProblem> CanonicalProblems();

}  // namespace motif::opt
