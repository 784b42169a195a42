// The null-space gaze (solver/gaze_cost.h): its gradient against central finite differences of
// H over the head coordinates (zero elsewhere), the head coordinates of the bundled humanoid,
// and a controller whose hand holds still while the head turns to the target.
#include "model/error.h"
#include "model/tasks.h"
#include "solver/controller.h"
#include "solver/gaze_cost.h"
#include "solver/ik.h"
#include "solver/rollout.h"
#include "tests/solver/test_models.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace motif::test {
namespace {

struct Humanoid {
  Model model = LoadUrdf(DefaultRobotPath());
  int target = AddObject(model, "target", Translation(0.6, 0.3, 0.8));
  int camera = model.BodyIndex("head_camera");
  std::vector<int> hands{model.BodyIndex("left_grasp"), model.BodyIndex("right_grasp")};
};

TEST(GazeCost, HeadCoordinatesAreThePanAndTiltOfTheHumanoid) {
  Humanoid h;
  const std::vector<int> head = GazeCost::HeadCoordinates(h.model, h.camera, h.hands);
  ASSERT_EQ(head.size(), 2u);
  EXPECT_EQ(h.model.coordinate(head[0]).name, "head_pan");
  EXPECT_EQ(h.model.coordinate(head[1]).name, "head_tilt");
  // Without hands to keep, the torso and the base turn the camera as well.
  EXPECT_GT(GazeCost::HeadCoordinates(h.model, h.camera, {}).size(), 2u);
  EXPECT_THROW(GazeCost(h.model, h.target, h.hands), InputError);  // an object is no camera
  EXPECT_THROW(GazeCost(h.model, h.camera, h.hands, -1.0), InputError);
  EXPECT_THROW(GazeCost(h.model, h.camera, h.hands, 1.0, 0.0), InputError);
}

TEST(GazeCost, GradientMatchesFiniteDifferencesOnTheHeadAndIsZeroElsewhere) {
  Humanoid h;
  GazeCost cost(h.model, h.camera, h.hands, 5.0, 0.2);
  cost.set_target(h.target);
  std::mt19937 rng(7);
  Data data(h.model);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q = RandomConfiguration(h.model, rng);
    ForwardKinematics(h.model, data, q);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(h.model.nq());
    const double H = cost.Evaluate(h.model, data, g);
    EXPECT_GE(H, 0.0);
    const double step = 1e-6;
    for (int i = 0; i < h.model.nq(); ++i) {
      const bool head = std::find(cost.head_coordinates().begin(), cost.head_coordinates().end(), i) != cost.head_coordinates().end();
      if (!head) {
        EXPECT_EQ(g[i], 0.0) << h.model.coordinate(i).name;
        continue;
      }
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += step;
      qm[i] -= step;
      Eigen::VectorXd scratch = Eigen::VectorXd::Zero(h.model.nq());
      ForwardKinematics(h.model, data, qp);
      const double Hp = cost.Evaluate(h.model, data, scratch);
      ForwardKinematics(h.model, data, qm);
      const double Hm = cost.Evaluate(h.model, data, scratch);
      EXPECT_NEAR(g[i], (Hp - Hm) / (2 * step), 1e-6 * std::max(1.0, std::abs(g[i]))) << h.model.coordinate(i).name;
    }
  }
  // No target: nothing.
  cost.set_target(0);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(h.model.nq());
  ForwardKinematics(h.model, data, NeutralConfiguration(h.model));
  EXPECT_EQ(cost.Evaluate(h.model, data, g), 0.0);
  EXPECT_EQ(g.norm(), 0.0);
}

// A controller holding the left hand where it is, with the gaze in its null space: the head
// turns to the target (gaze error from about 0.6 rad to below 0.02 rad in 3 s) and the hand
// does not move (below 1 mm).
TEST(GazeCost, InTheNullSpaceTheHeadTurnsAndTheHandHolds) {
  Humanoid h;
  const int hand = h.hands[0];
  Controller c(h.model);
  c.AddSecondaryCost(std::make_shared<JointLimitCost>(h.model));
  auto gaze = std::make_shared<GazeCost>(h.model, h.camera, h.hands, 5.0, 0.2);
  gaze->set_target(h.target);
  c.AddSecondaryCost(gaze);
  auto hold = std::make_shared<PositionTask>("hand", BodyRef::Of(hand), BodyRef::World(), BodyRef::World());
  c.SetTasks({hold});
  const Eigen::VectorXd q0 = NeutralConfiguration(h.model);
  c.Reset(q0);
  const GazeTask look("look", BodyRef::Of(h.camera), BodyRef::Of(h.target));
  Data data(h.model);
  auto gaze_error = [&](const Eigen::VectorXd& q, Vec3* p_hand) {
    ForwardKinematics(h.model, data, q);
    Eigen::VectorXd x(2);
    look.Value(h.model, data, nullptr, x);
    *p_hand = data.X_WB[hand].translation();
    return x.norm();
  };
  Vec3 p0, p1;
  const double e0 = gaze_error(q0, &p0);
  Eigen::VectorXd q = q0;
  for (int k = 0; k < 300; ++k) q = c.Step(0.01);
  const double e1 = gaze_error(q, &p1);
  std::printf("gaze error %.3f rad -> %.4f rad in 3 s; hand moved %.2e m\n", e0, e1, (p1 - p0).norm());
  EXPECT_GT(e0, 0.3);
  EXPECT_LT(e1, 0.02);
  EXPECT_LT((p1 - p0).norm(), 1e-3);
}

}  // namespace
}  // namespace motif::test
