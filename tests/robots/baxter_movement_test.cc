// Other robots through their description alone (issue 10): the stack primitive learnt on the
// humanoid's demonstrations, reproduced by Baxter and by Unitree H1 (../shared/robots,
// referenced, not copied) in scenes placed for them, from the requests in
// service/requests/robots/ (H1's legs locked by the request's "lock").
#include "support/time_scale.h"
#include "model/scene.h"
#include "service/movement_request.h"
#include "solver/learning/primitive.h"
#include "solver/movement/movement.h"

#include <gtest/gtest.h>

namespace motif::movement {
namespace {

std::string Source(const std::string& rel) { return std::string(MOTIF_SOURCE_DIR) + "/" + rel; }

struct Solved {
  MovementResult result;
  Eigen::VectorXd q_start;
  std::vector<int> locked;
};

Solved SolveRequestFile(const std::string& name) {
  MovementRequest request = LoadRequest(Source("service/requests/robots/" + name + ".json"));
  request.solver.time_limit = test::Scaled(request.solver.time_limit);  // support/time_scale.h
  MovementSpec spec = ToSpec(request);
  Movement m(spec);
  Solved s{m.Solve(), m.q_start(), {}};
  for (const std::string& j : spec.lock) s.locked.push_back(m.model().CoordinateIndex(j));
  return s;
}

void ExpectStacks(const std::string& robot) {
  for (const std::string& scene : {robot + "_stack", robot + "_stack_obstacle"}) {
    const Solved s = SolveRequestFile(scene);
    const MovementResult& r = s.result;
    EXPECT_EQ(r.status, MovementStatus::kConverged) << scene << ": " << MovementStatusName(r.status) << ": " << r.message;
    EXPECT_TRUE(r.worst.checked) << scene;
    EXPECT_GE(r.worst.distance, r.worst.required) << scene;
    EXPECT_LT(r.total, r.initial_total) << scene;
    // L1 ends on L2: the final task value is near the primitive's last mean.
    const int T = static_cast<int>(r.x.cols()) - 1;
    EXPECT_LT((r.x.col(T) - r.mean.col(T)).norm(), 0.02) << scene << ": " << r.x.col(T).transpose();
    for (int i : s.locked)
      EXPECT_LT((r.q.row(i).array() - s.q_start[i]).abs().maxCoeff(), 1e-5) << scene << ": locked joint " << r.joints[i];
  }
}

TEST(OtherRobots, BaxterStacks) { ExpectStacks("baxter"); }

TEST(OtherRobots, H1StacksWithItsLegsLocked) {
  const MovementRequest request = LoadRequest(Source("service/requests/robots/h1_stack.json"));
  EXPECT_EQ(request.lock.size(), 10u);
  ExpectStacks("h1");
}

}  // namespace
}  // namespace motif::movement
