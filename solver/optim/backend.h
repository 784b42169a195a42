#pragma once
/// Optimisation backends: Solve(problem, x0, options) → SolveResult, identical in form for
/// every backend.
///
/// Backends (names for --solver and the request's solver.name):
///   ipopt   Ipopt 3.11, interior point, MUMPS; the problem's second-order model as its exact
///           Hessian when the problem has one (the movement problem's Gauss–Newton Hessian,
///           gauss_newton.h), else its limited-memory (L-BFGS) Hessian; option
///           hessian_approximation limited-memory asks for L-BFGS on any problem
///   slsqp   NLopt LD_SLSQP   (gradient-based, sequential quadratic programming)
///   mma     NLopt LD_MMA     (gradient-based, method of moving asymptotes)
///   lbfgs   NLopt LD_LBFGS   (gradient-based, bound-constrained L-BFGS)
///   bobyqa  NLopt LN_BOBYQA  (derivative-free baseline, quadratic models)
///   cobyla  NLopt LN_COBYLA  (derivative-free baseline, linear models)
///   lm      Levenberg–Marquardt on the problem's second-order model (lm_backend.cc): per
///           iteration one evaluation of f, ∇f and B; the step solves
///           (B_FF + μ diag(B_FF)) p_F = −g_F − B_FX p_X over the free variables F (those not
///           held at a bound by a gradient pointing outwards); a free variable whose step would
///           leave its box joins X at its bound and the rest are solved again (the damped
///           model's minimiser on that face of the box); the step is accepted when f decreases; μ follows Nielsen's rule (÷ at most 3 after a good step,
///           × 2, 4, 8 … after a rejected one). Converged when the projected gradient is zero,
///           the model's predicted decrease or an accepted step's actual decrease is below
///           tolerance·|f|, or the step is below 1e-12 relative. Problems without a model get a
///           damped BFGS model instead (a quasi-Newton trust-region-like method).
///           max_iterations counts evaluations.
/// The NLopt names LD_SLSQP, LD_MMA, ... are accepted as aliases.
///
/// Statuses: converged (the backend's own convergence test passed; for Ipopt with the exact
/// Hessian also: at an iterate, the model's minimiser over the box predicts a decrease below
/// tolerance·|f| (lm's test, box_model.h), or the cost stayed within tolerance·max(1, |f|)
/// over the last 3 iterations, since Ipopt's own test is on the scaled gradient, which a
/// rollout cost with switches may never meet), iteration limit, time
/// limit, stalled (the backend stopped because round-off limited its progress before its
/// convergence test passed: NLopt's ROUNDOFF_LIMITED, Ipopt's Search_Direction_Becomes_Too_Small;
/// the result is the best point found and
/// may be near an optimum, but nothing says it is), failed (the backend gave up, or the
/// problem returned a non-finite cost or gradient, NonFiniteCost, which ends the solve at
/// once). Non-convergence is a status, never an
/// exception. SolveStatus::kInvalidInput is not returned by Solve (bad input throws, below);
/// it is the status the service layer reports for a request it could not accept.
///
/// Bad input is an exception: Solve throws InputError, naming what is wrong, for an unknown
/// backend, an x0 of the wrong size or with NaN, crossed or NaN bounds, bad limits, and any
/// extra option that is not on the backend's allow-list or out of its range. Exceptions
/// thrown by the problem's own evaluations (other than NonFiniteCost) are not swallowed
/// either: the backend stops and Solve rethrows them.
///
/// Limits. max_iterations and time_limit are the request's own limits; no extra option can
/// override them. The time limit is checked before every evaluation of the problem, so a solve
/// ends at most one evaluation (plus the backend's own bookkeeping) after its limit, with
/// status "time limit" and the best point evaluated so far.
///
/// Extra options (SolverOptions::extra, text values), the allow-list per backend:
///   ipopt  limited_memory_max_history  integer [1, 500]
///          limited_memory_update_type  bfgs | sr1
///          limited_memory_initialization  scalar1 | scalar2 | constant
///          mu_strategy                 monotone | adaptive
///          mu_init                     number (0, 1e3]
///          max_soc                     integer [0, 100]
///          mumps_mem_percent           integer [0, 1000]
///          nlp_scaling_method          none | gradient-based
///          obj_scaling_factor          number [1e-8, 1e8]
///          bound_push, bound_frac      number (0, 0.5]
///          acceptable_tol              number (0, 1e3]
///          acceptable_iter             integer [0, 1000]
///          print_level                 integer [0, 12] (Ipopt's iteration lines on stdout: the
///                                      DDS worker reads them as progress)
///          bound_mult_init_method      constant | mu-based
///          bound_mult_init_val         number (0, 1e3]
///          hessian_approximation       exact | limited-memory (default: exact when the problem
///                                      has a second-order model)
///   Defaults set unless the request sets them (this problem class has bounds only, no
///   constraints): max_soc 0 (a second-order correction needs constraints; 3.11 still tries
///   them, costing cost evaluations), mumps_mem_percent 5 (MUMPS's reserve), and with the exact
///   Hessian mu_strategy adaptive and bound_mult_init_method mu-based (the bound multipliers
///   start at μ/(distance to the bound) instead of 1: the via-point boxes are seldom active;
///   measurements in ipopt_backend.cc).
///   lm     initial_damping             number (0, 1e6]: μ₀ relative to the largest diagonal
///                                      entry of the model (default 1e-3)
///   slsqp, mma, lbfgs, bobyqa, cobyla (NLopt)
///          xtol_rel                    number [0, 1]
///          xtol_abs                    number [0, 1e3]
///          ftol_abs                    number [0, 1e3]
///          initial_step                number (0, 1e3]
/// Refused with an InputError that names the option and says why: options that write files or
/// print their documentation (Ipopt output_file, option_file_name, file_print_level,
/// print_user_options, print_options_documentation), and options that override the request's
/// own limits and tolerance (Ipopt max_iter, max_cpu_time, tol; NLopt maxeval, maxtime,
/// ftol_rel, stopval). Numbers must be finite and written in full (no trailing text).
///
/// Solving in parallel (the rule):
///  - NLopt backends and everything of ours below them are re-entrant: solves in threads of one
///    process give bit-identical results to serial ones, provided every solve owns its Problem
///    (and so its controller, tasks, cost terms and collision data; a movement problem built
///    per request does). tests/optim/parallel_test.cc checks it.
///  - Ipopt 3.11.9 with MUMPS (Debian 12) keeps global state and is not re-entrant: two solves
///    at once in one process crash. SolveIpopt therefore holds one process-wide lock for the
///    whole solve, so Ipopt solves from several threads run one after another (correct, not
///    parallel). To solve with Ipopt in parallel, use worker processes.
#include "solver/optim/problem.h"

#include <map>
#include <string>
#include <vector>

namespace motif::opt {

enum class SolveStatus { kConverged, kIterationLimit, kTimeLimit, kFailed, kInvalidInput, kStalled };
/// "converged", "iteration limit", "time limit", "failed", "invalid input", "stalled".
const char* SolveStatusName(SolveStatus status);

struct SolverOptions {
  std::string name = "ipopt";
  int max_iterations = 200;       ///< Ipopt iterations; NLopt: objective evaluations
  double time_limit = 0.0;        ///< wall-clock seconds, 0 = none
  double tolerance = 1e-8;        ///< relative tolerance on the cost (and Ipopt's tol)
  /// Extra backend options from the backend's allow-list (header), values as text.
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

/// Checks options.name, the limits and every extra option against the backend's allow-list;
/// throws InputError naming the first bad one.
void ValidateSolverOptions(const SolverOptions& options);

/// Solves `problem` from x0 (clamped into the bounds). Solver trouble is a status; bad input
/// (header) throws InputError; exceptions from the problem's evaluations propagate.
SolveResult Solve(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options);

// Backend entry points (used by Solve; options validated and canonical, x0 checked).
SolveResult SolveIpopt(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options);
SolveResult SolveNlopt(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options);
SolveResult SolveLevenbergMarquardt(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options);

}  // namespace motif::opt
