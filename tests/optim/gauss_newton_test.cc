// The Gauss–Newton model of every shipped request (gauss_newton.h, movement_problem.h):
//  - the weighted root vector ρ(θ) gives the total cost, Σ ρ² = C(θ);
//  - its Jacobian from exact forward sensitivities matches central differences of ρ over the
//    via-points (relative 1e-5), and the one from the recorded Jacobians (the model the
//    backends use) is close to it (the dropped J̇ terms; the measured error is printed);
//  - B from EvaluateWithModel is 2 J_ρᵀ J_ρ, symmetric positive semi-definite, and comes with
//    the same value and gradient as Evaluate.
#include "service/movement_request.h"
#include "service/regression.h"
#include "solver/optim/backend.h"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

namespace motif {
namespace {

class GaussNewton : public ::testing::TestWithParam<std::string> {};

double Relative(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / std::max(1e-12, b.norm()); }

TEST_P(GaussNewton, RootsGiveTheCostAndTheirJacobianMatchesCentralDifferences) {
  MovementRequest request = LoadRequest(GetParam());
  auto session = BuildSession(request);
  opt::MovementProblem& p = *session->problem;
  ASSERT_TRUE(p.has_hessian_model());
  // As in the adjoint test: where every distance is positive (penetration depths are not
  // smooth enough for differences), so at an L-BFGS optimum for a mean that runs through the
  // obstacle, slightly perturbed so that the gradient is not ~0.
  Eigen::VectorXd theta = p.initial();
  if (MinimumClearance(*session, p.EvaluateDetailed(theta).rollout.q) <= 0.0) {
    opt::SolverOptions o;
    o.name = "lbfgs";
    o.max_iterations = 200;
    theta = opt::Solve(p, theta, o).x;
    const Eigen::VectorXd lo = p.lower_bounds(), hi = p.upper_bounds();
    for (int i = 0; i < theta.size(); ++i) theta[i] += 0.003 * (hi[i] - lo[i]) * ((i % 3) - 1);
  }
  const opt::MovementEvaluation e = p.EvaluateDetailed(theta);
  ASSERT_GT(MinimumClearance(*session, e.rollout.q), 0.0);

  // Σ ρ² is the cost.
  Eigen::VectorXd rho;
  Eigen::MatrixXd J_fast, J_exact;
  p.GaussNewtonRoots(theta, rho, J_fast);
  EXPECT_NEAR(rho.squaredNorm(), e.total, 1e-9 * std::max(1.0, e.total)) << request.name;

  // Central differences of ρ over θ.
  const double h = 1e-5;
  Eigen::MatrixXd J_fd(rho.size(), theta.size());
  Eigen::VectorXd rp, rm;
  Eigen::MatrixXd unused;
  for (int i = 0; i < theta.size(); ++i) {
    Eigen::VectorXd tp = theta, tm = theta;
    tp[i] += h;
    tm[i] -= h;
    p.GaussNewtonRoots(tp, rp, unused);
    p.GaussNewtonRoots(tm, rm, unused);
    J_fd.col(i) = (rp - rm) / (2 * h);
  }
  p.mutable_setup().sensitivity = opt::SensitivityMode::kExact;
  p.GaussNewtonRoots(theta, rho, J_exact);
  p.mutable_setup().sensitivity = opt::SensitivityMode::kRecordedJacobians;
  const double err_exact = Relative(J_exact, J_fd), err_fast = Relative(J_fast, J_fd);
  std::printf("%s: %d roots, %d scaled and %d saturated steps; |J_rho| = %.4g, relative error vs central "
              "differences: exact sensitivities %.3g, recorded Jacobians %.3g\n",
              request.name.c_str(), static_cast<int>(rho.size()), e.rollout.scaled_steps, e.rollout.saturated_steps,
              J_fd.norm(), err_exact, err_fast);
  if (e.rollout.scaled_steps == 0) {
    EXPECT_LT(err_exact, 1e-5) << request.name;
  } else {
    // The velocity scale is held fixed (gauss_newton.h): not exact through scaled steps.
    EXPECT_LT(err_exact, 0.05) << request.name;
  }
  EXPECT_LT(err_fast, 0.1) << request.name << ": the recorded-Jacobian model drifted from the exact sensitivities";

  // B = 2 J_ρᵀ J_ρ with the value and gradient of Evaluate.
  Eigen::VectorXd g, g_model;
  Eigen::MatrixXd B;
  const double f = p.Evaluate(theta, &g);
  const double f_model = p.EvaluateWithModel(theta, &g_model, &B);
  EXPECT_EQ(f, f_model);
  EXPECT_LT((g - g_model).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + g.cwiseAbs().maxCoeff()));
  EXPECT_LT(Relative(B, 2.0 * J_fast.transpose() * J_fast), 1e-10);
  EXPECT_EQ(B, B.transpose());
  const Eigen::VectorXd eig = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(B).eigenvalues();
  EXPECT_GE(eig.minCoeff(), -1e-10 * eig.cwiseAbs().maxCoeff());
  // The model's gradient 2 J_ρᵀ ρ against the exact (adjoint) one.
  const double err_g = (2.0 * J_fast.transpose() * rho - g).norm() / g.norm();
  std::printf("%s: Gauss-Newton gradient 2 J_rho^T rho vs adjoint: relative %.3g\n", request.name.c_str(), err_g);
}

// With finite-difference gradients the problem offers no analytic model (its rollouts keep no
// per-step record), so Ipopt runs with its limited-memory Hessian instead of failing on the first
// EvaluateWithModel (the bench variant ipopt-fd was "invalid input" in every run).
TEST(GaussNewtonModel, NoneWithFiniteDifferenceGradientsAndIpoptStillSolves) {
  MovementRequest request = LoadRequest(std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack_left.json");
  request.gradient = opt::GradientMode::kFiniteDifference;
  request.solver.name = "ipopt";
  request.solver.max_iterations = 3;
  auto session = BuildSession(request);
  EXPECT_FALSE(session->problem->has_hessian_model());
  const opt::SolveResult r = opt::Solve(*session->problem, session->problem->initial(), request.solver);
  EXPECT_NE(r.status, opt::SolveStatus::kFailed) << r.message;
  EXPECT_TRUE(std::isfinite(r.cost)) << r.message;
}

INSTANTIATE_TEST_SUITE_P(Requests, GaussNewton, ::testing::ValuesIn(ShippedRequests()), [](const auto& param_info) {
  return std::filesystem::path(param_info.param).stem().string();
});

}  // namespace
}  // namespace motif
