#include "service/regression.h"

#include "model/error.h"
#include "service/movement_request.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace motif {

std::vector<std::string> ShippedRequests() {
  std::vector<std::string> out;
  const std::string dir = std::string(MOTIF_SERVICE_DIR) + "/requests";
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string p = e.path().string();
    if (e.path().extension() == ".json" && p.find(".primitive.") == std::string::npos) out.push_back(p);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string GoldenPath() { return std::string(MOTIF_SOURCE_ROOT) + "/tests/data/golden/movement_costs.json"; }

MovementRequest RegressionRequest(const std::string& request_path, const std::string& backend) {
  MovementRequest request = LoadRequest(request_path);
  UseBackend(request, backend);
  if (opt::IsDerivativeFree(backend)) request.solver.max_iterations = 400;
  return request;
}

nlohmann::json RegressionEntry(const std::string& request_path, const std::vector<std::string>& backends,
                               bool verbose) {
  nlohmann::json entry;
  {
    auto session = BuildSession(LoadRequest(request_path));
    nlohmann::json costs;
    for (const auto& [name, value] : session->problem->Breakdown(session->problem->initial())) costs[name] = value;
    entry["costs_at_mean"] = costs;
  }
  for (const std::string& b : backends) {
    auto session = BuildSession(RegressionRequest(request_path, b));
    const nlohmann::json r = SolveRequest(*session);
    const double total = r["cost"]["total"].get<double>();
    entry["backends"][b] = {{"status", r["status"]},
                            {"total", total},
                            {"bound", total * (1 + 1e-3) + 1e-6},
                            {"min_clearance", r["min_clearance"]},
                            {"joint_limit_margin", r["joint_limit_margin"]},
                            {"iterations", r["stats"]["iterations"]},
                            {"wall_time_s", r["stats"]["wall_time_s"]}};
    if (verbose)
      std::fprintf(stderr, "  %-16s %-7s %-16s total %12.6g  clearance %s  %.2f s\n",
                   std::filesystem::path(request_path).stem().c_str(), b.c_str(),
                   r["status"].get<std::string>().c_str(), total, r["min_clearance"].dump().c_str(),
                   r["stats"]["wall_time_s"].get<double>());
  }
  return entry;
}

}  // namespace motif
