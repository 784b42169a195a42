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
#include "service/movement_request.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace motif {

/// The shipped request files, sorted.
std::vector<std::string> ShippedRequests();
/// Default location of the golden file in the source tree.
std::string GoldenPath();
/// The request as the regression solves it with `backend`: the file's own settings on that
/// backend (UseBackend); the derivative-free baselines get a fixed budget of 400 evaluations.
MovementRequest RegressionRequest(const std::string& request_path, const std::string& backend);
/// Golden entry of one request: costs at the primitive mean, and per backend the solve of
/// RegressionRequest.
nlohmann::json RegressionEntry(const std::string& request_path, const std::vector<std::string>& backends,
                               bool verbose);

}  // namespace motif
