// Other robots through their description alone (issue 10): the stack primitive learnt on the
// humanoid's demonstrations, reproduced by Baxter (../shared/robots, referenced, not copied)
// in scenes placed for it.
#include "model/scene.h"
#include "solver/learning/primitive.h"
#include "solver/movement/movement.h"

#include <gtest/gtest.h>

namespace motif::movement {
namespace {

std::string Source(const std::string& rel) { return std::string(MOTIF_SOURCE_DIR) + "/" + rel; }

MovementResult SolveOn(const std::string& robot, const std::string& scene) {
  MovementSpec s;
  s.name = robot + "_" + scene;
  s.robot = LoadRobot(Source("model/assets/robots/" + robot + ".json"));
  s.scene = LoadScene(Source("model/assets/scenes/" + scene + ".json"));
  s.primitive = learning::LoadPrimitive(Source("service/requests/stack.primitive.json"));
  s.solver.name = "lbfgs";
  s.solver.max_iterations = 100;
  s.solver.tolerance = 1e-6;
  Movement m(s);
  return m.Solve();
}

TEST(OtherRobots, BaxterStacks) {
  for (const char* scene : {"baxter_stack", "baxter_stack_obstacle"}) {
    const MovementResult r = SolveOn("baxter", scene);
    EXPECT_EQ(r.status, MovementStatus::kConverged) << scene << ": " << MovementStatusName(r.status) << ": " << r.message;
    EXPECT_GE(r.worst.distance, r.worst.required) << scene;
  }
}

}  // namespace
}  // namespace motif::movement
