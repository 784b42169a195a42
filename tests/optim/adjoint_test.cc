// The adjoint gradient of every shipped request against central finite differences over the
// via-points, at the primitive mean and at a perturbed point: relative error ≤ 1e-5.
#include "model/error.h"
#include "service/movement_request.h"
#include "service/regression.h"
#include "solver/optim/adjoint.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

namespace motif {
namespace {

class AdjointGradient : public ::testing::TestWithParam<std::string> {};

double RelativeError(opt::MovementProblem& p, const Eigen::VectorXd& theta, Eigen::VectorXd* g_out = nullptr) {
  Eigen::VectorXd g;
  p.Evaluate(theta, &g);
  Eigen::VectorXd fd(theta.size());
  const double h = 1e-5;
  for (int i = 0; i < theta.size(); ++i) {
    Eigen::VectorXd tp = theta, tm = theta;
    tp[i] += h;
    tm[i] -= h;
    fd[i] = (p.Evaluate(tp, nullptr) - p.Evaluate(tm, nullptr)) / (2 * h);
  }
  if (g_out) *g_out = g;
  return (g - fd).norm() / std::max(1e-12, fd.norm());
}

// Checked where every distance of the collision cost is positive: signed penetration depths
// (libccd's MPR, model/collision.h) are continuous but not smooth enough for a 1e-5 check, so
// for a request whose primitive mean runs through the obstacle, the check runs at its optimum
// (clearance > 0, inside the cost margin, so the collision term is active) and near it.
TEST_P(AdjointGradient, MatchesCentralDifferences) {
  MovementRequest request = LoadRequest(GetParam());
  request.gradient = opt::GradientMode::kAdjoint;
  auto session = BuildSession(request);
  opt::MovementProblem& p = *session->problem;
  std::mt19937 rng(static_cast<unsigned>(request.seed) + 7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::VectorXd lo = p.lower_bounds(), hi = p.upper_bounds();
  Eigen::VectorXd base = p.initial();
  if (MinimumClearance(*session, p.EvaluateDetailed(base).rollout.q) <= 0.0) {
    opt::SolverOptions o;
    o.name = "lbfgs";
    o.max_iterations = 200;
    base = opt::Solve(p, base, o).x;
  }
  // Trial 0 at the base point (for a solved base, slightly off the optimum, where the gradient
  // is not ~0), trial 1 further away.
  const bool solved = (base - p.initial()).norm() > 0;
  for (int trial = 0; trial < 2; ++trial) {
    Eigen::VectorXd theta = base;
    const double spread = trial == 0 ? (solved ? 0.005 : 0.0) : 0.01;
    for (int i = 0; i < theta.size(); ++i) theta[i] += spread * (hi[i] - lo[i]) * u(rng);
    const double clearance = MinimumClearance(*session, p.EvaluateDetailed(theta).rollout.q);
    ASSERT_GT(clearance, 0.0) << "trial " << trial;
    Eigen::VectorXd g;
    const double err = RelativeError(p, theta, &g);
    EXPECT_LT(err, 1e-5) << request.name << " trial " << trial;
    std::printf("%s trial %d: clearance %.4f m, |g| = %.6g, relative error vs central differences %.3g\n",
                request.name.c_str(), trial, clearance, g.norm(), err);
  }
  const auto breakdown = p.Breakdown(base);
  for (const auto& [name, value] : breakdown) {
    if (name == "collision" && request.name == "stack_obstacle") {
      EXPECT_GT(value, 0.0) << "collision term inactive";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Requests, AdjointGradient, ::testing::ValuesIn(ShippedRequests()), [](const auto& param_info) {
  return std::filesystem::path(param_info.param).stem().string();
});

}  // namespace
}  // namespace motif
