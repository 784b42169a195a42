#include "solver/optim/backend.h"

#include "model/error.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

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
    case SolveStatus::kStalled: return "stalled";
  }
  return "?";
}

const std::vector<std::string>& BackendNames() {
  static const std::vector<std::string> names{"ipopt", "slsqp", "mma", "lbfgs", "bobyqa", "cobyla", "lm"};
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

namespace {

enum class OptionType { kInteger, kNumber, kChoice };
struct OptionRule {
  const char* name;
  OptionType type;
  double lo, hi;          // range of numbers and integers
  bool lo_open;           // (lo, hi] instead of [lo, hi]
  const char* choices;    // "a|b|c" for kChoice
};
constexpr OptionRule kIpoptOptions[] = {
    {"hessian_approximation", OptionType::kChoice, 0, 0, false, "exact|limited-memory"},
    {"limited_memory_max_history", OptionType::kInteger, 1, 500, false, nullptr},
    {"limited_memory_update_type", OptionType::kChoice, 0, 0, false, "bfgs|sr1"},
    {"limited_memory_initialization", OptionType::kChoice, 0, 0, false, "scalar1|scalar2|constant"},
    {"mu_strategy", OptionType::kChoice, 0, 0, false, "monotone|adaptive"},
    {"mu_init", OptionType::kNumber, 0, 1e3, true, nullptr},
    {"max_soc", OptionType::kInteger, 0, 100, false, nullptr},
    {"mumps_mem_percent", OptionType::kInteger, 0, 1000, false, nullptr},
    {"nlp_scaling_method", OptionType::kChoice, 0, 0, false, "none|gradient-based"},
    {"obj_scaling_factor", OptionType::kNumber, 1e-8, 1e8, false, nullptr},
    {"bound_push", OptionType::kNumber, 0, 0.5, true, nullptr},
    {"bound_frac", OptionType::kNumber, 0, 0.5, true, nullptr},
    {"acceptable_tol", OptionType::kNumber, 0, 1e3, true, nullptr},
    {"acceptable_iter", OptionType::kInteger, 0, 1000, false, nullptr},
    {"print_level", OptionType::kInteger, 0, 12, false, nullptr},
    {"bound_mult_init_method", OptionType::kChoice, 0, 0, false, "constant|mu-based"},
    {"bound_mult_init_val", OptionType::kNumber, 0, 1e3, true, nullptr},
};
constexpr OptionRule kNloptOptions[] = {
    {"xtol_rel", OptionType::kNumber, 0, 1, false, nullptr},
    {"xtol_abs", OptionType::kNumber, 0, 1e3, false, nullptr},
    {"ftol_abs", OptionType::kNumber, 0, 1e3, false, nullptr},
    {"initial_step", OptionType::kNumber, 0, 1e3, true, nullptr},
};
constexpr OptionRule kLmOptions[] = {
    {"initial_damping", OptionType::kNumber, 0, 1e6, true, nullptr},
};
struct Refusal {
  const char* name;
  const char* why;
};
constexpr Refusal kIpoptRefused[] = {
    {"output_file", "it writes a file"},
    {"option_file_name", "it reads a file"},
    {"file_print_level", "it writes a file"},
    {"print_user_options", "it prints"},
    {"print_options_documentation", "it prints"},
    {"max_iter", "it overrides the request's iteration limit (solver.max_iterations)"},
    {"max_cpu_time", "it overrides the request's time limit (solver.time_limit)"},
    {"tol", "it overrides the request's tolerance (solver.tolerance)"},
};
constexpr Refusal kNloptRefused[] = {
    {"maxeval", "it overrides the request's iteration limit (solver.max_iterations)"},
    {"maxtime", "it overrides the request's time limit (solver.time_limit)"},
    {"ftol_rel", "it overrides the request's tolerance (solver.tolerance)"},
    {"stopval", "it overrides the request's convergence test"},
};
constexpr Refusal kLmRefused[] = {
    {"max_iter", "it overrides the request's iteration limit (solver.max_iterations)"},
    {"tol", "it overrides the request's tolerance (solver.tolerance)"},
};

bool ParseInteger(const std::string& text, long& v) {
  if (text.empty()) return false;
  std::size_t i = (text[0] == '-' || text[0] == '+') ? 1 : 0;
  if (i == text.size() || text.size() > 12) return false;
  for (std::size_t k = i; k < text.size(); ++k)
    if (!std::isdigit(static_cast<unsigned char>(text[k]))) return false;
  v = std::stol(text);
  return true;
}

bool ParseNumber(const std::string& text, double& v) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text[0]))) return false;
  char* end = nullptr;
  errno = 0;
  v = std::strtod(text.c_str(), &end);
  return end && *end == '\0' && errno != ERANGE && std::isfinite(v);
}

std::string RangeText(const OptionRule& r) {
  auto num = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", x);
    return std::string(buf);
  };
  return std::string(r.lo_open ? "(" : "[") + num(r.lo) + ", " + num(r.hi) + "]";
}

template <std::size_t N, std::size_t M>
void CheckExtra(const std::string& backend, const std::string& key, const std::string& value,
                const OptionRule (&rules)[N], const Refusal (&refused)[M]) {
  const std::string what = "solver option '" + key + "' for " + backend;
  for (const Refusal& r : refused)
    if (key == r.name) throw InputError(what + " is not allowed: " + r.why);
  for (const OptionRule& r : rules) {
    if (key != r.name) continue;
    if (r.type == OptionType::kChoice) {
      const std::string choices = r.choices;
      std::size_t start = 0;
      while (start <= choices.size()) {
        const std::size_t bar = std::min(choices.find('|', start), choices.size());
        if (choices.compare(start, bar - start, value) == 0 && bar - start == value.size()) return;
        start = bar + 1;
      }
      throw InputError(what + ": '" + value + "' is not one of " + choices);
    }
    double v = 0;
    if (r.type == OptionType::kInteger) {
      long iv = 0;
      if (!ParseInteger(value, iv)) throw InputError(what + ": expected an integer, got '" + value + "'");
      v = static_cast<double>(iv);
    } else if (!ParseNumber(value, v)) {
      throw InputError(what + ": expected a finite number, got '" + value + "'");
    }
    const bool above_lo = r.lo_open ? v > r.lo : v >= r.lo;
    if (!above_lo || v > r.hi)
      throw InputError(what + ": " + value + " is outside " + RangeText(r));
    return;
  }
  std::string list;
  for (const OptionRule& r : rules) list += (list.empty() ? "" : ", ") + std::string(r.name);
  throw InputError(what + " is not known; allowed: " + list);
}

}  // namespace

void ValidateSolverOptions(const SolverOptions& options) {
  const std::string name = CanonicalBackendName(options.name);
  if (options.max_iterations <= 0)
    throw InputError("solver max_iterations must be > 0, got " + std::to_string(options.max_iterations));
  if (!(options.time_limit >= 0) || !std::isfinite(options.time_limit))
    throw InputError("solver time_limit must be a finite number >= 0, got " + std::to_string(options.time_limit));
  if (!(options.tolerance > 0) || !std::isfinite(options.tolerance))
    throw InputError("solver tolerance must be a finite number > 0, got " + std::to_string(options.tolerance));
  for (const auto& [key, value] : options.extra) {
    if (name == "ipopt")
      CheckExtra(name, key, value, kIpoptOptions, kIpoptRefused);
    else if (name == "lm")
      CheckExtra(name, key, value, kLmOptions, kLmRefused);
    else
      CheckExtra(name, key, value, kNloptOptions, kNloptRefused);
  }
}

SolveResult Solve(Problem& problem, const Eigen::VectorXd& x0, const SolverOptions& options) {
  ValidateSolverOptions(options);
  const std::string name = CanonicalBackendName(options.name);
  const int n = problem.num_variables();
  const Eigen::VectorXd lo = problem.lower_bounds(), hi = problem.upper_bounds();
  const std::string what = "problem '" + problem.name() + "': ";
  if (x0.size() != n)
    throw InputError(what + "x0 has " + std::to_string(x0.size()) + " entries, expected " + std::to_string(n));
  if (!x0.allFinite()) throw InputError(what + "x0 contains NaN or infinity");
  if (lo.size() != n || hi.size() != n)
    throw InputError(what + "bounds have " + std::to_string(lo.size()) + " and " + std::to_string(hi.size()) +
                     " entries, expected " + std::to_string(n));
  for (int i = 0; i < n; ++i)
    if (!(lo[i] <= hi[i]))
      throw InputError(what + "bounds of variable " + std::to_string(i) + " are crossed or NaN");
  // Start inside the bounds (every backend expects it; BOBYQA insists).
  const Eigen::VectorXd x_start = x0.cwiseMax(lo).cwiseMin(hi);
  SolverOptions o = options;
  o.name = name;
  problem.ResetCounters();
  SolveResult r = name == "ipopt" ? SolveIpopt(problem, x_start, o)
                  : name == "lm"  ? SolveLevenbergMarquardt(problem, x_start, o)
                                  : SolveNlopt(problem, x_start, o);
  r.solver = name;
  r.evaluations = problem.evaluations();
  r.gradient_evaluations = problem.gradient_evaluations();
  return r;
}

}  // namespace motif::opt
