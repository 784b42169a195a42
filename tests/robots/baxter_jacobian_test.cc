// Body, point, rotational and centre-of-mass Jacobians of Baxter (../shared/robots/baxter)
// against central finite differences of forward kinematics, in seeded random configurations.
#include "model/kinematics.h"
#include "model/model.h"
#include "support/jacobian_checks.h"

#include <gtest/gtest.h>

namespace motif {
namespace {

TEST(BaxterJacobianTest, MatchesFiniteDifferences) {
  const Model m = LoadUrdf(std::string(MOTIF_SHARED_DIR) + "/robots/baxter/baxter.urdf");
  ASSERT_EQ(m.nq(), 15);
  ASSERT_GE(m.FindBody("left_hand"), 0);
  ASSERT_GE(m.FindBody("right_hand"), 0);
  test::ExpectJacobiansMatchInRandomConfigurations(m, 31337u, 8);
}

}  // namespace
}  // namespace motif
