#include "solver/optim/backend.h"

#include "model/error.h"

#include <algorithm>
#include <cctype>

namespace motif::opt {
namespace {
struct Alias {
  const char* alias;
  const char* name;
};
constexpr Alias kAliases[] = {{"LD_SLSQP", "slsqp"}, {"LD_MMA", "mma"}, {"LD_LBFGS", "lbfgs"},
                              {"LN_BOBYQA", "bobyqa"}, {"LN_COBYLA", "cobyla"}, {"IPOPT", "ipopt"}};
}  // namespace

const char* SolveStatusName(SolveStatus status) {
  switch (status) {
    case SolveStatus::kConverged: return "converged";
    case SolveStatus::kIterationLimit: return "iteration limit";
    case SolveStatus::kTimeLimit: return "time limit";
    case SolveStatus::kFailed: return "failed";
    case SolveStatus::kInvalidInput: return "invalid input";
  }
  return "?";
}

const std::vector<std::string>& BackendNames() {
  static const std::vector<std::string> names{"ipopt", "slsqp", "mma", "lbfgs", "bobyqa", "cobyla"};
  return names;
}

bool IsBackend(const std::string& name) {
  const auto& n = BackendNames();
  if (std::find(n.begin(), n.end(), name) != n.end()) return true;
  for (const Alias& a : kAliases)
    if (name == a.alias) return true;
  return false;
}

std::string CanonicalBackendName(const std::string& name) {
  const auto& n = BackendNames();
  if (std::find(n.begin(), n.end(), name) != n.end()) return name;
  for (const Alias& a : kAliases)
    if (name == a.alias) return a.name;
  std::string list;
  for (const auto& b : n) list += (list.empty() ? "" : ", ") + b;
  throw InputError("unknown solver '" + name + "'; expected one of " + list + " (or LD_SLSQP, LD_MMA, LD_LBFGS, "
                   "LN_BOBYQA, LN_COBYLA)");
}

bool IsDerivativeFree(const std::string& name) {
  const std::string c = CanonicalBackendName(name);
  return c == "bobyqa" || c == "cobyla";
}

SolveResult Solve(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options) {
  SolveResult invalid;
  invalid.status = SolveStatus::kInvalidInput;
  invalid.solver = options.name;
  invalid.x = x0;
  std::string name;
  try {
    name = CanonicalBackendName(options.name);
  } catch (const InputError& e) {
    invalid.message = e.what();
    return invalid;
  }
  invalid.solver = name;
  const int n = problem.num_variables();
  const Eigen::VectorXd lo = problem.lower_bounds(), hi = problem.upper_bounds();
  if (x0.size() != n) {
    invalid.message = "x0 has " + std::to_string(x0.size()) + " entries, problem '" + problem.name() + "' has " +
                      std::to_string(n) + " variables";
    return invalid;
  }
  if (!x0.allFinite()) {
    invalid.message = "x0 contains NaN or infinity";
    return invalid;
  }
  if (lo.size() != n || hi.size() != n) {
    invalid.message = "bounds of problem '" + problem.name() + "' have the wrong size";
    return invalid;
  }
  for (int i = 0; i < n; ++i)
    if (!(lo[i] <= hi[i])) {
      invalid.message = "bounds of variable " + std::to_string(i) + " are crossed or NaN";
      return invalid;
    }
  if (options.max_iterations <= 0 || options.time_limit < 0 || !(options.tolerance > 0)) {
    invalid.message = "solver options: max_iterations must be > 0, time_limit >= 0, tolerance > 0";
    return invalid;
  }
  // Start inside the bounds (every backend expects it; BOBYQA insists).
  const Eigen::VectorXd x_start = x0.cwiseMax(lo).cwiseMin(hi);
  SolverOptions o = options;
  o.name = name;
  problem.ResetCounters();
  SolveResult r = name == "ipopt" ? SolveIpopt(problem, x_start, o) : SolveNlopt(problem, x_start, o);
  r.solver = name;
  r.evaluations = problem.evaluations();
  r.gradient_evaluations = problem.gradient_evaluations();
  return r;
}

}  // namespace motif::opt
