// Every backend runs the same canonical problems; statuses for limits, bad input and a
// problem that returns NaN.
#include "model/error.h"
#include "solver/optim/backend.h"
#include "solver/optim/canonical.h"

#include <gtest/gtest.h>

#include <cmath>

namespace motif::opt {
namespace {

class Backends : public ::testing::TestWithParam<std::string> {};

// COBYLA's linear models crawl along Rosenbrock's valley: in 6-D it does not get near the
// minimum within the evaluation budget. That is a property of the method, recorded here so
// a change shows; it must still make clear progress.
bool KnownSlow(const std::string& backend, const std::string& problem) {
  return backend == "cobyla" && problem == "rosenbrock6";
}

TEST_P(Backends, SolveCanonicalProblems) {
  const std::string name = GetParam();
  for (CanonicalProblem& c : CanonicalProblems()) {
    SolverOptions o;
    o.name = name;
    o.max_iterations = name == "ipopt" ? 500 : 20000;
    o.tolerance = 1e-10;
    const double f0 = c.problem->Evaluate(c.x0, nullptr);
    const SolveResult r = Solve(*c.problem, c.x0, o);
    const std::string what = name + " on " + c.problem->name() + ": " + r.message;
    EXPECT_GT(r.evaluations, 0);
    EXPECT_EQ(r.gradient_evaluations > 0, !IsDerivativeFree(name)) << what;
    EXPECT_GE(r.wall_time_s, 0.0);
    EXPECT_FALSE(r.history.empty());
    EXPECT_EQ(r.solver, name);
    if (KnownSlow(name, c.problem->name())) {
      EXPECT_LT(r.cost, 0.3 * f0) << what;
      continue;
    }
    // MMA and COBYLA reach the Rosenbrock minima (to ~1e-7) only at the evaluation limit.
    const bool slow_method = name == "mma" || name == "cobyla";
    EXPECT_TRUE(r.status == SolveStatus::kConverged || (slow_method && r.status == SolveStatus::kIterationLimit))
        << what;
    const double x_tol = IsDerivativeFree(name) ? 1e-3 : 1e-4;
    EXPECT_LT((r.x - c.solution).cwiseAbs().maxCoeff(), x_tol) << what;
    EXPECT_NEAR(r.cost, c.optimal_cost, 1e-6 + 1e-6 * std::abs(c.optimal_cost)) << what;
  }
}

TEST_P(Backends, IterationLimitIsAStatus) {
  CanonicalProblem c = Rosenbrock(6);
  SolverOptions o;
  o.name = GetParam();
  o.max_iterations = 3;
  const SolveResult r = Solve(*c.problem, c.x0, o);
  EXPECT_EQ(r.status, SolveStatus::kIterationLimit) << r.message;
  EXPECT_TRUE(r.x.allFinite());
}

TEST_P(Backends, InvalidInputIsAStatus) {
  CanonicalProblem c = Rosenbrock(2);
  SolverOptions o;
  o.name = GetParam();
  EXPECT_EQ(Solve(*c.problem, Eigen::VectorXd::Zero(3), o).status, SolveStatus::kInvalidInput);
  Eigen::VectorXd nan = c.x0;
  nan[0] = NAN;
  const SolveResult r = Solve(*c.problem, nan, o);
  EXPECT_EQ(r.status, SolveStatus::kInvalidInput);
  EXPECT_NE(r.message.find("NaN"), std::string::npos) << r.message;
}

// A cost that turns NaN away from the start: the backend must report failure (or stop
// early), never an exception and never a NaN result.
class NanProblem final : public Problem {
 public:
  std::string name() const override { return "nan_trap"; }
  int num_variables() const override { return 2; }
  Eigen::VectorXd lower_bounds() const override { return Eigen::VectorXd::Constant(2, -5.0); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::VectorXd::Constant(2, 5.0); }

 protected:
  double DoEvaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad) override {
    if (grad) *grad = Eigen::Vector2d(-1.0, -1.0);
    return x.sum() > 0.5 ? NAN : -x.sum();
  }
};

TEST_P(Backends, NonFiniteCostIsReportedNotThrown) {
  NanProblem p;
  SolverOptions o;
  o.name = GetParam();
  o.max_iterations = 200;
  SolveResult r;
  EXPECT_NO_THROW(r = Solve(p, Eigen::Vector2d(0, 0), o));
  EXPECT_NE(r.status, SolveStatus::kConverged) << r.message;
  EXPECT_TRUE(r.x.allFinite());
  EXPECT_TRUE(std::isfinite(r.cost));
  EXPECT_LE(r.x.sum(), 0.5 + 1e-12);
}

INSTANTIATE_TEST_SUITE_P(All, Backends, ::testing::ValuesIn(BackendNames()),
                         [](const auto& param_info) { return param_info.param; });

TEST(BackendNames, AliasesAndUnknown) {
  EXPECT_EQ(CanonicalBackendName("LD_SLSQP"), "slsqp");
  EXPECT_EQ(CanonicalBackendName("LN_BOBYQA"), "bobyqa");
  EXPECT_THROW(CanonicalBackendName("snopt"), InputError);
  CanonicalProblem c = Rosenbrock(2);
  SolverOptions o;
  o.name = "snopt";
  const SolveResult r = Solve(*c.problem, c.x0, o);
  EXPECT_EQ(r.status, SolveStatus::kInvalidInput);
  EXPECT_NE(r.message.find("snopt"), std::string::npos);
}

TEST(BackendOptions, IpoptOptionsPassThroughAndBadOnesAreInvalidInput) {
  CanonicalProblem c = Rosenbrock(2);
  SolverOptions o;
  o.name = "ipopt";
  o.extra["limited_memory_max_history"] = "12";
  o.extra["mu_strategy"] = "adaptive";
  EXPECT_EQ(Solve(*c.problem, c.x0, o).status, SolveStatus::kConverged);
  o.extra["no_such_option"] = "1";
  EXPECT_EQ(Solve(*c.problem, c.x0, o).status, SolveStatus::kInvalidInput);
}

}  // namespace
}  // namespace motif::opt
