// Heap allocations of one cost evaluation and one cost+gradient evaluation of every shipped
// request after the first (warm-up) evaluation: none (malloc and operator new counted,
// tests/support/allocation_counter.h). The counts are printed, so a regression shows its size.
//
// The one exception is outside motif: where a carried object penetrates an obstacle (the
// primitive mean of stack_obstacle runs through it), libccd's EPA mallocs its polytope for
// the depth of a cylinder–box pair (model/collision.h, "Allocation"). That is measured and
// printed at the mean; the zero is asserted at a point of the same request where every
// distance is positive (a few L-BFGS steps away), and no operator new is allowed anywhere.
#include "service/movement_request.h"
#include "service/regression.h"
#include "support/allocation_counter.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

namespace motif {
namespace {

class EvaluationAllocations : public ::testing::TestWithParam<std::string> {};

struct Counts {
  test::Allocations value, gradient;
};

Counts Count(opt::MovementProblem& p, const Eigen::VectorXd& theta) {
  Eigen::VectorXd theta2 = theta;
  theta2.array() += 1e-4;  // a second point, so nothing can be served from a cache
  Eigen::VectorXd g(theta.size());
  double f = 0;
  // Warm-up: sizes every buffer.
  p.Evaluate(theta, &g);
  p.Evaluate(theta2, nullptr);
  p.Evaluate(theta, nullptr);
  p.Evaluate(theta2, &g);
  Counts c;
  c.value = test::CountAllocations([&] { f += p.Evaluate(theta, nullptr); });
  c.gradient = test::CountAllocations([&] { f += p.Evaluate(theta2, &g); });
  EXPECT_TRUE(std::isfinite(f));
  return c;
}

void Print(const std::string& what, const Counts& c) {
  std::printf("%s: value %ld mallocs (%ld operator new), value+gradient %ld mallocs (%ld operator new)\n",
              what.c_str(), c.value.malloc, c.value.operator_new, c.gradient.malloc, c.gradient.operator_new);
}

TEST_P(EvaluationAllocations, NoneAfterTheFirst) {
  MOTIF_REQUIRE_ALLOCATION_COUNTING();
  MovementRequest request = LoadRequest(GetParam());
  request.gradient = opt::GradientMode::kAdjoint;
  auto session = BuildSession(request);
  opt::MovementProblem& p = *session->problem;
  Eigen::VectorXd theta = p.initial();
  const Counts at_mean = Count(p, theta);
  Print(request.name + " at the primitive mean", at_mean);
  EXPECT_EQ(at_mean.value.operator_new, 0) << request.name;
  EXPECT_EQ(at_mean.gradient.operator_new, 0) << request.name;
  if (MinimumClearance(*session, p.EvaluateDetailed(theta).rollout.q) <= 0.0) {
    opt::SolverOptions o;
    o.name = "lbfgs";
    o.max_iterations = 60;
    theta = opt::Solve(p, theta, o).x;
    ASSERT_GT(MinimumClearance(*session, p.EvaluateDetailed(theta).rollout.q), 0.0);
    const Counts clear = Count(p, theta);
    Print(request.name + " where every distance is positive", clear);
    EXPECT_EQ(clear.value.malloc, 0) << request.name;
    EXPECT_EQ(clear.gradient.malloc, 0) << request.name;
  } else {
    EXPECT_EQ(at_mean.value.malloc, 0) << request.name;
    EXPECT_EQ(at_mean.gradient.malloc, 0) << request.name;
  }
}

INSTANTIATE_TEST_SUITE_P(Requests, EvaluationAllocations, ::testing::ValuesIn(ShippedRequests()),
                         [](const auto& param_info) { return std::filesystem::path(param_info.param).stem().string(); });

}  // namespace
}  // namespace motif
