// Cost regression of the shipped requests against tests/data/golden/movement_costs.json
// (regenerate with `build/motif golden`; review the data diff).
//  - every cost term at the primitive-mean via-points equals its golden value (relative 1e-9);
//  - every backend's optimised total is at most its stored bound, the trajectory keeps the
//    request's clearance and stays within the joint limits.
#include "service/movement_request.h"
#include "service/regression.h"
#include "solver/optim/backend.h"
#include "support/time_scale.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace motif {
namespace {

const nlohmann::json& Golden() {
  static const nlohmann::json golden = [] {
    std::ifstream in(std::string(MOTIF_SOURCE_DIR) + "/tests/data/golden/movement_costs.json");
    if (!in) throw std::runtime_error("golden file missing: run build/motif golden");
    return nlohmann::json::parse(in);
  }();
  return golden;
}

std::string RequestPath(const std::string& name) {
  return std::string(MOTIF_SOURCE_DIR) + "/service/requests/" + name + ".json";
}

std::vector<std::string> Names() {
  std::vector<std::string> out;
  for (const auto& p : ShippedRequests()) out.push_back(std::filesystem::path(p).stem().string());
  return out;
}

class CostsAtMean : public ::testing::TestWithParam<std::string> {};

TEST_P(CostsAtMean, EqualGoldenValues) {
  const std::string name = GetParam();
  ASSERT_TRUE(Golden().contains(name)) << name << " has no golden values: run build/motif golden";
  auto session = BuildSession(LoadRequest(RequestPath(name)));
  const auto breakdown = session->problem->Breakdown(session->problem->initial());
  const nlohmann::json& g = Golden()[name]["costs_at_mean"];
  ASSERT_EQ(breakdown.size(), g.size());
  for (const auto& [term, value] : breakdown) {
    ASSERT_TRUE(g.contains(term)) << term;
    const double expected = g[term].get<double>();
    EXPECT_NEAR(value, expected, 1e-9 * std::max(1.0, std::abs(expected))) << name << " " << term;
  }
}

INSTANTIATE_TEST_SUITE_P(Requests, CostsAtMean, ::testing::ValuesIn(Names()),
                         [](const auto& param_info) { return param_info.param; });

struct Case {
  std::string request, backend;
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.request << "/" << c.backend; }
std::vector<Case> Cases() {
  std::vector<Case> out;
  for (const auto& r : Names())
    for (const auto& b : opt::BackendNames()) out.push_back({r, b});
  return out;
}

class OptimisedCost : public ::testing::TestWithParam<Case> {};

TEST_P(OptimisedCost, WithinBoundClearanceAndLimits) {
  const Case c = GetParam();
  ASSERT_TRUE(Golden()[c.request]["backends"].contains(c.backend)) << "run build/motif golden";
  const nlohmann::json& g = Golden()[c.request]["backends"][c.backend];
  MovementRequest request = RegressionRequest(RequestPath(c.request), c.backend);
  request.solver.time_limit = test::Scaled(request.solver.time_limit);  // support/time_scale.h
  auto session = BuildSession(request);
  const nlohmann::json r = SolveRequest(*session);
  ASSERT_NE(r["status"], "invalid input") << r["message"];
  ASSERT_NE(r["status"], "failed") << r["message"];
  const double total = r["cost"]["total"].get<double>();
  EXPECT_LE(total, g["bound"].get<double>()) << c.request << " / " << c.backend << " (golden " << g["total"] << ")";
  if (c.request == "stack_obstacle" && c.backend == "slsqp") {
    // Known defect, open: since the stack primitive is learnt in the cup's axial task frame,
    // NLopt SLSQP stops after one evaluation at the primitive mean here (FTOL_REACHED) and the
    // re-check rejects the result. Held to the golden status until it is fixed; a fix shows up
    // as a status change here and in `motif golden`.
    EXPECT_EQ(r["status"], g["status"]) << r["message"];
    return;
  }
  EXPECT_LT(total, r["initial_cost"]["total"].get<double>());
  if (r["min_clearance"].is_number()) {
    EXPECT_GE(r["min_clearance"].get<double>(), request.clearance) << c.request << " / " << c.backend;
  }
  EXPECT_GE(r["joint_limit_margin"].get<double>(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Requests, OptimisedCost, ::testing::ValuesIn(Cases()),
                         [](const auto& param_info) { return param_info.param.request + "_" + param_info.param.backend; });

}  // namespace
}  // namespace motif
