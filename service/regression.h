#pragma once
/// Cost regression of the shipped requests (service/requests/*.json): the values `ctest`
/// compares against, and the command that regenerates them (`motif golden`).
///
/// Golden file (JSON), per request:
///   {"<request>": {"costs_at_mean": {"total": …, "imitation": …, …},     every cost term at
///                                                                        the primitive-mean via-points
///                  "backends": {"<backend>": {"status", "total", "bound", "min_clearance",
///                                             "joint_limit_margin", "iterations"}}}}
/// bound = total · (1 + 1e-3) + 1e-6: the optimised total may not exceed it.
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace motif {

/// The shipped request files, sorted.
std::vector<std::string> ShippedRequests();
/// Default location of the golden file in the source tree.
std::string GoldenPath();
/// Solver options used for the regression of each backend (the request's own, with the name
/// replaced; the derivative-free baselines get 400 evaluations, a fixed budget).
nlohmann::json RegressionEntry(const std::string& request_path, const std::vector<std::string>& backends,
                               bool verbose);

}  // namespace motif
