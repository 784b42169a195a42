// Ipopt's return "search direction becomes too small" is the status `stalled`, not `failed`.
// stack_left asked for a tolerance Ipopt cannot reach with the Gauss–Newton Hessian (1e-14, no
// acceptable level) ends there, at the optimum of the ordinary solve.
#include "service/movement_request.h"
#include "solver/optim/backend.h"

#include <gtest/gtest.h>

#include <cmath>

namespace motif {
namespace {

MovementRequest StackLeft() {
  MovementRequest r = LoadRequest(std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack_left.json");
  UseBackend(r, "ipopt");
  r.solver.record_history = false;
  return r;
}

TEST(IpoptStatus, SearchDirectionTooSmallIsStalledAtTheOptimum) {
  auto reference = BuildSession(StackLeft());
  const opt::SolveResult ordinary =
      opt::Solve(*reference->problem, reference->problem->initial(), reference->request.solver);
  ASSERT_EQ(ordinary.status, opt::SolveStatus::kConverged) << ordinary.message;

  MovementRequest tight = StackLeft();
  tight.solver.tolerance = 1e-14;
  tight.solver.max_iterations = 1000;
  tight.solver.extra = {{"acceptable_iter", "0"}};
  auto session = BuildSession(tight);
  const opt::SolveResult r = opt::Solve(*session->problem, session->problem->initial(), session->request.solver);
  EXPECT_EQ(r.status, opt::SolveStatus::kStalled) << r.message;
  EXPECT_NE(r.message.find("search direction"), std::string::npos) << r.message;
  EXPECT_LT(r.iterations, 1000);
  ASSERT_TRUE(std::isfinite(r.cost));
  EXPECT_NEAR(r.cost, ordinary.cost, 1e-6 * ordinary.cost);
  EXPECT_EQ(opt::SolveStatusName(opt::SolveStatus::kStalled), std::string("stalled"));
}

}  // namespace
}  // namespace motif
