// NLopt adapter: LD_SLSQP, LD_MMA, LD_LBFGS and the derivative-free LN_BOBYQA, LN_COBYLA on
// the same Problem. NLopt has no iteration count of its own: an "iteration" is one cost
// evaluation, and max_iterations caps evaluations.
#include "solver/optim/backend.h"

#include <nlopt.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>

namespace motif::opt {
namespace {

struct Context {
  Problem* problem;
  bool record;
  double time_limit;  // 0: none
  std::chrono::steady_clock::time_point start;
  Eigen::VectorXd x, grad, best_x;
  double best_f = INFINITY;
  std::vector<double> history;
  double scale = 1.0;  // NLopt sees scale · f (SLSQP: see SolveNlopt); best_f and history are f
  std::string error;
  bool time_out = false, non_finite = false;
  std::exception_ptr exception;  // thrown by the problem: rethrown by SolveNlopt
};

// The time limit is checked before every evaluation (NLopt's own maxtime only after one).
double Objective(unsigned n, const double* x, double* grad, void* data) {
  auto* c = static_cast<Context*>(data);
  if (c->time_limit > 0 &&
      std::chrono::duration<double>(std::chrono::steady_clock::now() - c->start).count() > c->time_limit) {
    c->time_out = true;
    throw nlopt::forced_stop();
  }
  c->x = Eigen::Map<const Eigen::VectorXd>(x, n);
  try {
    const double f = c->problem->Evaluate(c->x, grad ? &c->grad : nullptr);
    if (grad) Eigen::Map<Eigen::VectorXd>(grad, n) = c->scale * c->grad;
    if (f < c->best_f) {
      c->best_f = f;
      c->best_x = c->x;
    }
    if (c->record) c->history.push_back(c->best_f);
    return c->scale * f;
  } catch (const NonFiniteCost& e) {
    c->error = e.what();
    c->non_finite = true;
  } catch (...) {
    c->exception = std::current_exception();
  }
  throw nlopt::forced_stop();
}

nlopt::algorithm Algorithm(const std::string& name) {
  if (name == "slsqp") return nlopt::LD_SLSQP;
  if (name == "mma") return nlopt::LD_MMA;
  if (name == "lbfgs") return nlopt::LD_LBFGS;
  if (name == "bobyqa") return nlopt::LN_BOBYQA;
  return nlopt::LN_COBYLA;
}

}  // namespace

SolveResult SolveNlopt(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options) {
  SolveResult r;
  r.solver = options.name;
  const int n = problem.num_variables();
  nlopt::opt opt(Algorithm(options.name), static_cast<unsigned>(n));
  const Eigen::VectorXd lo = problem.lower_bounds(), hi = problem.upper_bounds();
  opt.set_lower_bounds(std::vector<double>(lo.data(), lo.data() + n));
  opt.set_upper_bounds(std::vector<double>(hi.data(), hi.data() + n));
  opt.set_maxeval(options.max_iterations);
  if (options.time_limit > 0) opt.set_maxtime(options.time_limit);
  opt.set_ftol_rel(options.tolerance);
  const auto start = std::chrono::steady_clock::now();
  Context ctx{&problem, options.record_history, options.time_limit, start, {}, {}, x0, INFINITY, {}, 1.0, {}, false, false, {}};
  // SLSQP starts its quasi-Newton model at the identity, so its first step is −∇f clipped to the
  // bounds. With the collision hinge at a start in contact the gradient is large (|∇f| ~ 1e4 on
  // stack_obstacle), and that step's line search failed five times and gave up at the start
  // (NLopt then reports FTOL_REACHED). SLSQP therefore minimises f / max(1, |∇f(x0)|): one
  // evaluation at x0 (counted), the same minimiser; ftol_abs is scaled with it.
  if (options.name == "slsqp") {
    Eigen::VectorXd g0(n);
    try {
      const double f0 = problem.Evaluate(x0, &g0);
      if (f0 < ctx.best_f) ctx.best_f = f0, ctx.best_x = x0;
      if (std::isfinite(g0.norm())) ctx.scale = 1.0 / std::max(1.0, g0.norm());
    } catch (const NonFiniteCost&) {
      // left to the solve, which reports it as usual
    }
  }
  for (const auto& [key, value] : options.extra) {
    // Validated against the allow-list already (backend.cc).
    const double v = std::strtod(value.c_str(), nullptr);
    if (key == "xtol_rel") opt.set_xtol_rel(v);
    if (key == "xtol_abs") opt.set_xtol_abs(v);
    if (key == "ftol_abs") opt.set_ftol_abs(v * ctx.scale);
    if (key == "initial_step") opt.set_initial_step(v);
  }
  opt.set_min_objective(Objective, &ctx);
  std::vector<double> x(x0.data(), x0.data() + n);
  double f = NAN;
  nlopt::result res = nlopt::FAILURE;
  try {
    res = opt.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) {
    res = nlopt::ROUNDOFF_LIMITED;
  } catch (const nlopt::forced_stop&) {
    res = nlopt::FORCED_STOP;
  } catch (const std::exception& e) {
    ctx.error = e.what();
    res = nlopt::FAILURE;
  }
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (ctx.exception) std::rethrow_exception(ctx.exception);
  r.iterations = problem.evaluations();
  r.history = ctx.history;
  if (ctx.time_out) res = nlopt::MAXTIME_REACHED;
  switch (res) {
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
    case nlopt::FTOL_REACHED:
    case nlopt::XTOL_REACHED:
      r.status = SolveStatus::kConverged;
      r.message = "NLopt: converged (code " + std::to_string(static_cast<int>(res)) + ")";
      break;
    case nlopt::ROUNDOFF_LIMITED:
      // The method could not make progress for round-off: its convergence test did not pass.
      r.status = SolveStatus::kStalled;
      r.message = "NLopt: stopped by round-off before its convergence test passed (ROUNDOFF_LIMITED)";
      break;
    case nlopt::MAXEVAL_REACHED:
      r.status = SolveStatus::kIterationLimit;
      r.message = "NLopt: maximum number of evaluations reached";
      break;
    case nlopt::MAXTIME_REACHED:
      r.status = SolveStatus::kTimeLimit;
      r.message = "NLopt: time limit reached";
      break;
    default:
      r.status = SolveStatus::kFailed;
      r.message = ctx.non_finite ? "NLopt: stopped, " + ctx.error
                                 : "NLopt: failed (code " + std::to_string(static_cast<int>(res)) + ")";
      if (!ctx.non_finite && !ctx.error.empty()) r.message += ": " + ctx.error;
      break;
  }
  if (std::isfinite(ctx.best_f)) {
    r.x = ctx.best_x;
    r.cost = ctx.best_f;
  } else {
    r.x = x0;
    r.cost = NAN;
  }
  return r;
}

}  // namespace motif::opt
