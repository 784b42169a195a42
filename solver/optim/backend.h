#pragma once
/// Optimisation backends: Solve(problem, x0, options) → SolveResult, identical in form for
/// every backend.
///
/// Backends (names for --solver and the request's solver.name):
///   ipopt   Ipopt 3.11, interior point, limited-memory (L-BFGS) Hessian, MUMPS
///   slsqp   NLopt LD_SLSQP   (gradient-based, sequential quadratic programming)
///   mma     NLopt LD_MMA     (gradient-based, method of moving asymptotes)
///   lbfgs   NLopt LD_LBFGS   (gradient-based, bound-constrained L-BFGS)
///   bobyqa  NLopt LN_BOBYQA  (derivative-free baseline, quadratic models)
///   cobyla  NLopt LN_COBYLA  (derivative-free baseline, linear models)
/// The NLopt names LD_SLSQP, LD_MMA, ... are accepted as aliases.
///
/// Statuses: converged (the backend's own convergence test passed), iteration limit, time
/// limit, failed (the backend gave up, or the problem returned a non-finite value), invalid
/// input (bad x0, bounds or options; nothing was solved). Non-convergence is a status, never
/// an exception.
#include "solver/optim/problem.h"

#include <map>
#include <string>
#include <vector>

namespace motif::opt {

enum class SolveStatus { kConverged, kIterationLimit, kTimeLimit, kFailed, kInvalidInput };
/// "converged", "iteration limit", "time limit", "failed", "invalid input".
const char* SolveStatusName(SolveStatus status);

struct SolverOptions {
  std::string name = "ipopt";
  int max_iterations = 200;       ///< Ipopt iterations; NLopt: objective evaluations
  double time_limit = 0.0;        ///< wall-clock seconds, 0 = none
  double tolerance = 1e-8;        ///< relative tolerance on the cost (and Ipopt's tol)
  /// Extra backend options, passed through verbatim: Ipopt option names (numbers, integers
  /// and strings are told apart by the text), or for NLopt "xtol_rel", "ftol_abs",
  /// "initial_step".
  std::map<std::string, std::string> extra;
  bool record_history = true;     ///< keep the cost after every iteration
};

struct SolveResult {
  SolveStatus status = SolveStatus::kFailed;
  std::string solver;             ///< backend name
  std::string message;            ///< backend's own word (e.g. Ipopt's return code)
  Eigen::VectorXd x;              ///< best point found (x0 if nothing better)
  double cost = 0.0;              ///< f(x)
  int iterations = 0;
  int evaluations = 0;            ///< cost evaluations
  int gradient_evaluations = 0;
  double wall_time_s = 0.0;
  std::vector<double> history;    ///< cost per iteration (Ipopt) or per improving evaluation (NLopt)
};

/// The registered backend names, in the order above.
const std::vector<std::string>& BackendNames();
/// True if `name` (or an alias) names a backend.
bool IsBackend(const std::string& name);
/// Canonical name for a name or alias; throws InputError listing the valid names.
std::string CanonicalBackendName(const std::string& name);
/// True for the derivative-free baselines.
bool IsDerivativeFree(const std::string& name);

/// Solves `problem` from x0. Throws nothing for solver trouble (see the status); returns
/// status invalid input for a wrong-sized or non-finite x0, crossed bounds or an unknown
/// backend, with the message naming what was wrong.
SolveResult Solve(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options);

// Backend entry points (used by Solve; options.name already canonical, x0 checked).
SolveResult SolveIpopt(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options);
SolveResult SolveNlopt(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options);

}  // namespace motif::opt
