// NLopt adapter: LD_SLSQP, LD_MMA, LD_LBFGS and the derivative-free LN_BOBYQA, LN_COBYLA on
// the same Problem. NLopt has no iteration count of its own: an "iteration" is one cost
// evaluation, and max_iterations caps evaluations.
#include "solver/optim/backend.h"

#include <nlopt.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>

namespace motif::opt {
namespace {

struct Context {
  Problem* problem;
  bool record;
  Eigen::VectorXd x, grad, best_x;
  double best_f = INFINITY;
  std::vector<double> history;
  std::string error;
};

double Objective(unsigned n, const double* x, double* grad, void* data) {
  auto* c = static_cast<Context*>(data);
  c->x = Eigen::Map<const Eigen::VectorXd>(x, n);
  try {
    const double f = c->problem->Evaluate(c->x, grad ? &c->grad : nullptr);
    if (grad) Eigen::Map<Eigen::VectorXd>(grad, n) = c->grad;
    if (f < c->best_f) {
      c->best_f = f;
      c->best_x = c->x;
    }
    if (c->record) c->history.push_back(c->best_f);
    return f;
  } catch (const std::exception& e) {
    c->error = e.what();
    throw nlopt::forced_stop();
  }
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
  for (const auto& [key, value] : options.extra) {
    char* end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    const bool number = end && *end == '\0' && !value.empty();
    if (!number || (key != "xtol_rel" && key != "ftol_abs" && key != "xtol_abs" && key != "initial_step")) {
      r.status = SolveStatus::kInvalidInput;
      r.message = "NLopt option '" + key + "' = '" + value +
                  "' not understood (expected xtol_rel, xtol_abs, ftol_abs or initial_step with a number)";
      r.x = x0;
      return r;
    }
    if (key == "xtol_rel") opt.set_xtol_rel(v);
    if (key == "xtol_abs") opt.set_xtol_abs(v);
    if (key == "ftol_abs") opt.set_ftol_abs(v);
    if (key == "initial_step") opt.set_initial_step(v);
  }
  Context ctx{&problem, options.record_history, {}, {}, x0, INFINITY, {}, {}};
  opt.set_min_objective(Objective, &ctx);
  std::vector<double> x(x0.data(), x0.data() + n);
  double f = NAN;
  const auto start = std::chrono::steady_clock::now();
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
  r.iterations = problem.evaluations();
  r.history = ctx.history;
  switch (res) {
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
    case nlopt::FTOL_REACHED:
    case nlopt::XTOL_REACHED:
      r.status = SolveStatus::kConverged;
      r.message = "NLopt: converged (code " + std::to_string(static_cast<int>(res)) + ")";
      break;
    case nlopt::ROUNDOFF_LIMITED:
      r.status = SolveStatus::kConverged;
      r.message = "NLopt: stopped by round-off (result usable)";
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
      r.message = "NLopt: failed (code " + std::to_string(static_cast<int>(res)) + ")";
      if (!ctx.error.empty()) r.message += ": " + ctx.error;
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
