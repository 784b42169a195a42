// Projection of demonstrations into the relative task space (L1 in L2), polar angles, choice.
#include "model/error.h"
#include "solver/learning/task_space.h"

#include <gtest/gtest.h>

#include <cmath>

namespace motif::learning {
namespace {

Eigen::Quaterniond Rz(double a) { return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ())); }
Eigen::Quaterniond Ry(double a) { return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY())); }

TEST(TaskSpace, PositionOfL1InTheFrameOfARotatedL2) {
  Demonstration d;
  d.label = "1";
  const Eigen::Vector3d p2(0.5, -0.1, 0.75);
  const Eigen::Quaterniond q2 = Rz(M_PI / 2);
  for (int i = 0; i < 3; ++i) {
    // L1 1 m along world +x of L2, i.e. along L2's −y axis; then moving up.
    d.objects["l1"].Add(i, p2 + Eigen::Vector3d(1.0, 0.0, 0.1 * i), Eigen::Quaterniond::Identity());
    d.objects["l2"].Add(i, p2, q2);
  }
  const TaskSpace s{"l1", "l2", Symmetry::kNone, false, 2};
  const TaskTrajectory tr = ProjectDemonstration(d, s, "mem");
  ASSERT_EQ(tr.size(), 3);
  EXPECT_EQ(tr.x.cols(), 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(tr.t[i], i, 1e-12);
    EXPECT_NEAR(tr.x(i, 0), 0.0, 1e-12);
    EXPECT_NEAR(tr.x(i, 1), -1.0, 1e-12);
    EXPECT_NEAR(tr.x(i, 2), 0.1 * i, 1e-12);
  }
  // World coordinates without L2.
  TaskSpace world;
  world.l1 = "l1";
  const TaskTrajectory w = ProjectDemonstration(d, world, "mem");
  EXPECT_NEAR(w.x(2, 0), 1.5, 1e-12);
  EXPECT_NEAR(w.x(2, 2), 0.95, 1e-12);
}

TEST(TaskSpace, L2IsInterpolatedAtL1sSampleTimes) {
  Demonstration d;
  d.objects["l1"].Add(0.0, Eigen::Vector3d(1, 0, 0), Eigen::Quaterniond::Identity());
  d.objects["l1"].Add(0.5, Eigen::Vector3d(1, 0, 0), Eigen::Quaterniond::Identity());
  d.objects["l1"].Add(1.0, Eigen::Vector3d(1, 0, 0), Eigen::Quaterniond::Identity());
  d.objects["l2"].Add(0.0, Eigen::Vector3d(0, 0, 0), Eigen::Quaterniond::Identity());
  d.objects["l2"].Add(1.0, Eigen::Vector3d(0.4, 0, 0), Eigen::Quaterniond::Identity());
  const TaskTrajectory tr = ProjectDemonstration(d, {"l1", "l2", Symmetry::kNone, false, 2}, "mem");
  EXPECT_NEAR(tr.x(1, 0), 0.8, 1e-12);
  EXPECT_NEAR(tr.x(2, 0), 0.6, 1e-12);
}

TEST(TaskSpace, PolarAnglesOfTheTippedAxisAndPoleHandling) {
  Demonstration d;
  const double phi = 2.5;  // tip direction in L2's frame (L2 turned by 0.4 about z)
  const Eigen::Quaterniond q2 = Rz(0.4);
  for (int i = 0; i <= 20; ++i) {
    const double beta = M_PI / 2 * i / 20.0;  // z axis tipped from vertical to horizontal
    const Eigen::Quaterniond q21 = Rz(phi) * Ry(beta) * Rz(-phi);
    d.objects["l1"].Add(0.1 * i, Eigen::Vector3d::Zero(), q2 * q21);
    d.objects["l2"].Add(0.1 * i, Eigen::Vector3d::Zero(), q2);
  }
  TaskSpace s{"l1", "l2", Symmetry::kNone, true, 2};
  const TaskTrajectory tr = ProjectDemonstration(d, s, "mem");
  ASSERT_EQ(tr.x.cols(), 5);
  for (int i = 0; i <= 20; ++i) {
    EXPECT_NEAR(tr.x(i, 3), M_PI / 2 * i / 20.0, 1e-9) << i;
    // At i = 0 the axis is on the pole: φ is held at the first defined value.
    EXPECT_NEAR(tr.x(i, 4), phi, 1e-9) << i;
  }
  EXPECT_EQ(s.ComponentNames(), (std::vector<std::string>{"x", "y", "z", "theta", "phi"}));
}

TEST(TaskSpace, AzimuthIsUnwrappedAndAlignedAcrossDemos) {
  std::vector<Demonstration> demos(2);
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i <= 40; ++i) {
      // x axis horizontal, turning from 170° to 190° (crossing ±180°), second demo offset.
      const double yaw = (170.0 + 0.5 * i) * M_PI / 180.0 + (k == 1 ? 2 * M_PI * 3 : 0.0);
      demos[k].objects["l1"].Add(0.1 * i, Eigen::Vector3d::Zero(), Rz(yaw));
    }
  TaskSpace s{"l1", "", Symmetry::kNone, true, 0};
  const std::vector<TaskTrajectory> tr = ProjectDemonstrations(demos, s, "mem");
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(tr[k].x(0, 3), M_PI / 2, 1e-9);
    for (int i = 1; i <= 40; ++i) EXPECT_NEAR(tr[k].x(i, 4) - tr[k].x(i - 1, 4), 0.5 * M_PI / 180.0, 1e-9);
    // Same branch for both (the second was 3 turns further), mean within ±π.
    EXPECT_NEAR(tr[k].x(0, 4), tr[0].x(0, 4), 1e-9);
    EXPECT_LE(std::abs(tr[k].x.col(4).mean()), M_PI + 1e-9);
    EXPECT_NEAR(std::remainder(tr[k].x(0, 4) - 170.0 * M_PI / 180.0, 2 * M_PI), 0.0, 1e-9);
  }
}

TEST(TaskSpace, ChoosesPolarAnglesOnlyWhenL1Turns) {
  std::vector<Demonstration> still(2), tipped(2), yawed(2);
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i <= 10; ++i) {
      const Eigen::Vector3d p(0.01 * i, 0, 0);
      still[k].objects["a"].Add(i, p, Rz(0.1 * k));
      still[k].objects["b"].Add(i, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
      tipped[k].objects["a"].Add(i, p, Ry(0.15 * i));
      tipped[k].objects["b"].Add(i, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
      yawed[k].objects["a"].Add(i, p, Rz(0.15 * i));
      yawed[k].objects["b"].Add(i, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
    }
  EXPECT_FALSE(ChooseTaskSpace(still, "a", "b", "mem").polar);
  const TaskSpace t = ChooseTaskSpace(tipped, "a", "b", "mem");
  EXPECT_TRUE(t.polar);
  EXPECT_EQ(t.axis, 2);  // z and x both turn by 1.5 rad: z wins the tie
  const TaskSpace y = ChooseTaskSpace(yawed, "a", "b", "mem");
  EXPECT_TRUE(y.polar);
  EXPECT_EQ(y.axis, 0);
  EXPECT_NEAR(AxisTravel(yawed, "a", "b", "mem")[2], 0.0, 1e-9);
}

TEST(TaskSpace, MissingObjectOrTooFewSamplesIsAnInputError) {
  Demonstration d;
  d.label = "3";
  d.first_line = 17;
  d.objects["l1"].Add(0.0, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  try {
    ProjectDemonstration(d, {"l1", "l2", Symmetry::kNone, false, 2}, "f.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("f.csv:17:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'l2'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ProjectDemonstration(d, {"l1", "", Symmetry::kNone, false, 2}, "f.csv"), InputError);
}

}  // namespace
}  // namespace motif::learning
