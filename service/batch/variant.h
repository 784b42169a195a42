#pragma once
/// Solver variants of `motif bench`: a backend with its gradient, iteration budget, backend
/// options and number of starts, named so that results can be grouped by it.
///
/// A variant is written as a spec, `BACKEND[/MODIFIER]...`, or as the name of an entry of a
/// variants file. Modifiers:
///   fd | adjoint        gradient by central finite differences | the exact adjoint (default:
///                       the request's own setting)
///   starts=N            multi-start: the primitive mean, then N−1 seeded perturbations of it
///                       (see PerturbedStart), best result kept (successful first, then cost)
///   iterations=N        iteration budget (Ipopt iterations, NLopt evaluations); default: the
///                       request's, and at least 400 for the derivative-free baselines (as the
///                       regression does)
///   spread=F            perturbation of the extra starts, a fraction of each bound's half-width
///                       (default 0.5)
///   NAME=VALUE          a backend option passed through (Ipopt option names, NLopt xtol_rel, …)
/// e.g. `ipopt`, `slsqp/fd`, `ipopt/starts=8`, `ipopt/mu_strategy=adaptive`.
///
/// Variants file (JSON object; service/batch/variants.json is the shipped one):
///   {"<name>": {"spec": "<spec as above>", "description": "…"}, …}
/// The list `all` expands to every registered backend (opt::BackendNames(), so a new backend
/// shows up without a change here) followed by every entry of the variants file.
#include "service/movement_request.h"

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace motif::batch {

struct Variant {
  std::string name;                 ///< as given (spec or file entry name)
  std::string spec;                 ///< the spec it was parsed from
  std::string description;
  std::string backend;              ///< canonical backend name
  std::optional<opt::GradientMode> gradient;
  std::optional<int> max_iterations;
  std::map<std::string, std::string> options;
  int starts = 1;
  double spread = 0.5;
};

/// Parses a spec; throws InputError naming the spec and the bad part.
Variant ParseVariant(const std::string& spec);

/// Named variants of a file (name → variant); throws InputError naming the file and entry.
std::map<std::string, Variant> LoadVariantFile(const std::string& path);
/// The shipped variants file (service/batch/variants.json in the source tree).
std::string DefaultVariantFile();

/// Expands a comma-separated list of specs, file entry names and `all`; throws InputError for
/// an empty list, an unknown name or a duplicate.
std::vector<Variant> ExpandVariants(const std::vector<std::string>& items,
                                    const std::map<std::string, Variant>& named);

/// The request as the variant solves it: backend (UseBackend), gradient, iteration budget,
/// options; `time_limit` > 0 replaces the request's time limit.
MovementRequest ApplyVariant(const MovementRequest& request, const Variant& variant, double time_limit);

/// Start number `k` ≥ 1 of a multi-start: every variable of the primitive-mean via-points
/// `initial` moved by spread·u·(upper − lower)/2, u uniform in [−1, 1] from
/// std::mt19937(seed·1000003 + k), then clipped into [lower, upper]. The same request seed
/// gives the same starts for every variant.
Eigen::VectorXd PerturbedStart(const Eigen::VectorXd& initial, const Eigen::VectorXd& lower,
                               const Eigen::VectorXd& upper, double spread, long long seed, int k);

}  // namespace motif::batch
