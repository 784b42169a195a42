// Every backend runs the same canonical problems; statuses for limits and a problem that
// returns NaN; bad input, bad options and a throwing problem are exceptions.
#include "model/error.h"
#include "solver/optim/backend.h"
#include "solver/optim/canonical.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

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
    // BOBYQA at this tolerance ends with NLopt's ROUNDOFF_LIMITED next to the minimum: status
    // "stalled" (not converged: its own test did not pass), the point still checked below.
    const bool slow_method = name == "mma" || name == "cobyla";
    EXPECT_TRUE(r.status == SolveStatus::kConverged || (slow_method && r.status == SolveStatus::kIterationLimit) ||
                (name == "bobyqa" && r.status == SolveStatus::kStalled))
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

TEST_P(Backends, InvalidInputThrows) {
  CanonicalProblem c = Rosenbrock(2);
  SolverOptions o;
  o.name = GetParam();
  EXPECT_THROW(Solve(*c.problem, Eigen::VectorXd::Zero(3), o), InputError);
  Eigen::VectorXd nan = c.x0;
  nan[0] = NAN;
  try {
    Solve(*c.problem, nan, o);
    ADD_FAILURE() << "no exception for a NaN start";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("NaN"), std::string::npos) << e.what();
  }
  o.max_iterations = 0;
  EXPECT_THROW(Solve(*c.problem, c.x0, o), InputError);
  o.max_iterations = 10;
  o.tolerance = NAN;
  EXPECT_THROW(Solve(*c.problem, c.x0, o), InputError);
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

TEST_P(Backends, NonFiniteCostIsAFailedSolve) {
  NanProblem p;
  SolverOptions o;
  o.name = GetParam();
  o.max_iterations = 200;
  SolveResult r;
  EXPECT_NO_THROW(r = Solve(p, Eigen::Vector2d(0, 0), o));
  EXPECT_EQ(r.status, SolveStatus::kFailed) << r.message;
  EXPECT_NE(r.message.find("not finite"), std::string::npos) << r.message;
  EXPECT_TRUE(r.x.allFinite());
  EXPECT_TRUE(std::isfinite(r.cost));
  EXPECT_LE(r.x.sum(), 0.5 + 1e-12);
}

// A problem that throws (a bug or bad data inside an evaluation): not swallowed.
class ThrowingProblem final : public Problem {
 public:
  std::string name() const override { return "throws"; }
  int num_variables() const override { return 2; }
  Eigen::VectorXd lower_bounds() const override { return Eigen::VectorXd::Constant(2, -5.0); }
  Eigen::VectorXd upper_bounds() const override { return Eigen::VectorXd::Constant(2, 5.0); }

 protected:
  double DoEvaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad) override {
    if (++calls_ == 4) throw std::out_of_range("table lookup out of range");
    // Rosenbrock: no backend is done within three evaluations.
    const double a = 1 - x[0], b = x[1] - x[0] * x[0];
    if (grad) *grad = Eigen::Vector2d(-2 * a - 400 * x[0] * b, 200 * b);
    return a * a + 100 * b * b;
  }

 private:
  int calls_ = 0;
};

TEST_P(Backends, ExceptionsFromTheProblemPropagate) {
  ThrowingProblem p;
  SolverOptions o;
  o.name = GetParam();
  EXPECT_THROW(Solve(p, Eigen::Vector2d(-3, 4), o), std::out_of_range);
}

// Each evaluation takes 30 ms; a 0.2 s limit must stop the solve within one evaluation of it.
class SlowProblem final : public Problem {
 public:
  explicit SlowProblem(CanonicalProblem c) : c_(std::move(c)) {}
  std::string name() const override { return "slow_" + c_.problem->name(); }
  int num_variables() const override { return c_.problem->num_variables(); }
  Eigen::VectorXd lower_bounds() const override { return c_.problem->lower_bounds(); }
  Eigen::VectorXd upper_bounds() const override { return c_.problem->upper_bounds(); }

 protected:
  double DoEvaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad) override {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(30);
    while (std::chrono::steady_clock::now() < until) {
    }
    return c_.problem->Evaluate(x, grad);
  }

 private:
  CanonicalProblem c_;
};

TEST_P(Backends, TimeLimitOvershootsByAtMostOneEvaluation) {
  SlowProblem p(Rosenbrock(6));
  SolverOptions o;
  o.name = GetParam();
  o.max_iterations = 100000;
  o.tolerance = 1e-14;
  o.time_limit = 0.2;
  const SolveResult r = Solve(p, Rosenbrock(6).x0, o);
  EXPECT_EQ(r.status, SolveStatus::kTimeLimit) << r.message;
  // One evaluation is 30 ms; 60 ms of slack for the backend's own work on a loaded machine.
  EXPECT_LT(r.wall_time_s, 0.2 + 0.03 + 0.06) << r.message;
  EXPECT_TRUE(r.x.allFinite());
}

INSTANTIATE_TEST_SUITE_P(All, Backends, ::testing::ValuesIn(BackendNames()),
                         [](const auto& param_info) { return param_info.param; });

// Records every evaluation of a canonical problem: its point and whether the gradient and model
// came with it.
class RecordingProblem final : public Problem {
 public:
  explicit RecordingProblem(CanonicalProblem c) : c_(std::move(c)) {}
  std::string name() const override { return c_.problem->name(); }
  int num_variables() const override { return c_.problem->num_variables(); }
  Eigen::VectorXd lower_bounds() const override { return c_.problem->lower_bounds(); }
  Eigen::VectorXd upper_bounds() const override { return c_.problem->upper_bounds(); }
  bool has_hessian_model() const override { return true; }
  struct Call {
    Eigen::VectorXd x;
    bool model;
  };
  std::vector<Call> calls;

 protected:
  double DoEvaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad) override {
    calls.push_back({x, false});
    return c_.problem->Evaluate(x, grad);
  }
  double DoEvaluateWithModel(const Eigen::VectorXd& x, Eigen::VectorXd& grad, Eigen::MatrixXd& B) override {
    calls.push_back({x, true});
    return c_.problem->EvaluateWithModel(x, &grad, &B);
  }

 private:
  CanonicalProblem c_;
};

// With the exact Hessian, Ipopt's trial point gets its value, gradient and model from one
// evaluation while trials are being accepted. A point whose value came alone is one Ipopt
// accepted when it asks for the gradient next (a value, then the model at the same point: after
// a rejected trial); the trial after it is evaluated with its model at once. The optimum is
// Rosenbrock's (x = 1), as with separate evaluations.
TEST(IpoptExact, TheTrialAfterAnAcceptedPointIsEvaluatedOnce) {
  RecordingProblem p(Rosenbrock(6));
  SolverOptions o;
  o.name = "ipopt";
  o.max_iterations = 500;
  o.tolerance = 1e-10;
  const SolveResult r = Solve(p, Rosenbrock(6).x0, o);
  ASSERT_EQ(r.status, SolveStatus::kConverged) << r.message;
  EXPECT_LT((r.x - Eigen::VectorXd::Ones(6)).norm(), 1e-4);
  ASSERT_FALSE(p.calls.empty());
  EXPECT_TRUE(p.calls[0].model) << "the starting point";
  int pairs = 0, models = 0;
  for (std::size_t i = 1; i + 1 < p.calls.size(); ++i) {
    if (!(p.calls[i].model && !p.calls[i - 1].model && p.calls[i].x == p.calls[i - 1].x)) continue;
    ++pairs;
    EXPECT_TRUE(p.calls[i + 1].model) << "evaluation " << i + 1 << " of " << p.calls.size();
  }
  for (const auto& c : p.calls) models += c.model;
  EXPECT_GT(pairs, 0) << "Rosenbrock's line search backtracks: both kinds of evaluation occur";
  EXPECT_GT(models, static_cast<int>(p.calls.size()) / 2) << models << " of " << p.calls.size();
}

// With the exact Hessian, Ipopt stops when the model at an iterate predicts less than
// tolerance·|f| for its minimiser over the box: on the bounded quadratic (exact model, active
// bounds) that is the first iterate close enough to clamp(c), long before Ipopt's own test on
// the barrier problem, and the cost is within the tolerance of the optimum. On Rosenbrock
// (optimum 0, so the test asks for a decrease below 1e-18) it does not stop early.
TEST(IpoptExact, StopsWhenTheModelPredictsADecreaseBelowTheTolerance) {
  CanonicalProblem q = BoundedQuadratic();
  SolverOptions o;
  o.name = "ipopt";
  o.max_iterations = 500;
  o.tolerance = 1e-6;
  const SolveResult r = Solve(*q.problem, q.x0, o);
  ASSERT_EQ(r.status, SolveStatus::kConverged) << r.message;
  EXPECT_NE(r.message.find("predicted decrease"), std::string::npos) << r.message;
  EXPECT_LE(r.cost - q.optimal_cost, 1e-6 * q.optimal_cost);
  EXPECT_LT((r.x - q.solution).cwiseAbs().maxCoeff(), 1e-3);

  CanonicalProblem rb = Rosenbrock(6);
  const SolveResult s = Solve(*rb.problem, rb.x0, o);
  ASSERT_EQ(s.status, SolveStatus::kConverged) << s.message;
  EXPECT_LT((s.x - rb.solution).cwiseAbs().maxCoeff(), 1e-4) << s.message;
}

TEST(BackendNames, AliasesAndUnknown) {
  EXPECT_EQ(CanonicalBackendName("LD_SLSQP"), "slsqp");
  EXPECT_EQ(CanonicalBackendName("LN_BOBYQA"), "bobyqa");
  EXPECT_THROW(CanonicalBackendName("snopt"), InputError);
  CanonicalProblem c = Rosenbrock(2);
  SolverOptions o;
  o.name = "snopt";
  try {
    Solve(*c.problem, c.x0, o);
    ADD_FAILURE() << "unknown backend accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("snopt"), std::string::npos);
  }
}

TEST(BackendOptions, AllowedOptionsPassThrough) {
  CanonicalProblem c = Rosenbrock(2);
  SolverOptions o;
  o.name = "ipopt";
  o.extra["limited_memory_max_history"] = "12";
  o.extra["mu_strategy"] = "adaptive";
  o.extra["max_soc"] = "0";
  o.extra["bound_mult_init_method"] = "constant";
  o.extra["bound_mult_init_val"] = "1";
  EXPECT_EQ(Solve(*c.problem, c.x0, o).status, SolveStatus::kConverged);
  // A number option written without a decimal point is still a number (Ipopt refused "10" as an
  // integer for its Number-typed obj_scaling_factor until the option's own type was used).
  o.extra["obj_scaling_factor"] = "10";
  o.extra["mu_init"] = "1";
  EXPECT_EQ(Solve(*c.problem, c.x0, o).status, SolveStatus::kConverged);
  SolverOptions n;
  n.name = "lbfgs";
  n.extra["xtol_rel"] = "1e-10";
  n.extra["initial_step"] = "0.1";
  EXPECT_EQ(Solve(*c.problem, c.x0, n).status, SolveStatus::kConverged);
}

// Every refusal is an InputError whose message names the option.
void ExpectRefused(const std::string& backend, const std::string& key, const std::string& value) {
  CanonicalProblem c = Rosenbrock(2);
  SolverOptions o;
  o.name = backend;
  o.extra[key] = value;
  try {
    Solve(*c.problem, c.x0, o);
    ADD_FAILURE() << backend << " accepted " << key << " = " << value;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'" + key + "'"), std::string::npos) << e.what();
  }
}

TEST(BackendOptions, UnknownFileWritingLimitOverridingAndOutOfRangeOptionsAreRefused) {
  ExpectRefused("ipopt", "no_such_option", "1");
  ExpectRefused("ipopt", "output_file", "/tmp/ipopt.out");
  ExpectRefused("ipopt", "file_print_level", "5");
  ExpectRefused("ipopt", "print_level", "13");
  ExpectRefused("ipopt", "max_iter", "107");
  ExpectRefused("ipopt", "max_cpu_time", "1000");
  ExpectRefused("ipopt", "tol", "1e-3");
  ExpectRefused("ipopt", "mu_strategy", "sometimes");
  ExpectRefused("ipopt", "bound_mult_init_method", "zero");
  ExpectRefused("ipopt", "bound_mult_init_val", "0");
  ExpectRefused("ipopt", "limited_memory_max_history", "12.5");
  ExpectRefused("ipopt", "limited_memory_max_history", "0");
  ExpectRefused("ipopt", "acceptable_tol", "nan");
  ExpectRefused("ipopt", "acceptable_tol", "1e-4x");
  ExpectRefused("lbfgs", "maxeval", "100000");
  ExpectRefused("lbfgs", "maxtime", "1000");
  ExpectRefused("lbfgs", "ftol_rel", "0.1");
  ExpectRefused("slsqp", "initial_step", "-1");
  ExpectRefused("mma", "ftol_abs", "1e400");
  ExpectRefused("bobyqa", "xtol_rel", "NaN");
  ExpectRefused("cobyla", "mu_strategy", "adaptive");  // an Ipopt option for NLopt
}

}  // namespace
}  // namespace motif::opt
