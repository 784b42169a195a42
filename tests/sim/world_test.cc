// The Bullet world agrees with the model: link poses against forward kinematics, servos
// holding the humanoid under gravity, one joint's step response, grasp and release.
#include "sim/world.h"

#include "model/body_schema.h"
#include "model/dynamics.h"
#include "model/error.h"
#include "model/kinematics.h"
#include "model/scene.h"
#include "tests/support/humanoid_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace motif::sim {
namespace {

using Humanoid = test::HumanoidScene;

Eigen::VectorXd RandomConfiguration(const Model& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    std::uniform_real_distribution<double> u(std::max(c.lower, -3.0), std::min(c.upper, 3.0));
    q[i] = u(rng);
  }
  return q;
}

double AngleBetween(const Mat3& a, const Mat3& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

TEST(World, LinkPosesMatchForwardKinematics) {
  Humanoid h = test::LoadHumanoidScene();
  std::mt19937 rng(7);
  Data data(h.model);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(h.model, rng);
    World world(h.model, h.scene, q);
    ForwardKinematics(h.model, data, q);
    double worst_p = 0.0, worst_r = 0.0;
    for (int b = 1; b < h.model.num_bodies(); ++b) {
      const Iso3 X = world.BodyPose(b);
      worst_p = std::max(worst_p, (X.translation() - data.X_WB[b].translation()).norm());
      worst_r = std::max(worst_r, AngleBetween(X.linear(), data.X_WB[b].linear()));
    }
    EXPECT_LT(worst_p, 1e-9) << "trial " << trial;
    EXPECT_LT(worst_r, 1e-9) << "trial " << trial;
    // Measured coordinates are what was set (mimic joints follow their master).
    EXPECT_LT((world.JointPositions() - q).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(World, CarriedObjectPoseMatchesBodySchema) {
  Humanoid h = test::LoadHumanoidScene();
  std::mt19937 rng(11);
  const int cup = h.model.BodyIndex("cup_red"), hand = h.model.BodyIndex("left_grasp");
  Data data(h.model);
  ForwardKinematics(h.model, data, h.q0);
  Attach(h.model, data, cup, hand);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(h.model, rng);
    World world(h.model, h.scene, q);  // the carried cup is grasped in physics too
    EXPECT_TRUE(world.IsGrasped(cup));
    EXPECT_EQ(world.GraspingBody(cup), hand);
    ForwardKinematics(h.model, data, q);
    EXPECT_LT((world.BodyPose(cup).translation() - data.X_WB[cup].translation()).norm(), 1e-9);
    EXPECT_LT(AngleBetween(world.BodyPose(cup).linear(), data.X_WB[cup].linear()), 1e-9);
  }
}

// Both actuations (sim/world.h): the explicit computed torques and Bullet's joint motors.
class HoldsTheStartPose : public testing::TestWithParam<WorldOptions::Actuation> {};

TEST_P(HoldsTheStartPose, UnderGravity) {
  Humanoid h = test::LoadHumanoidScene();
  WorldOptions options;
  options.actuation = GetParam();
  World world(h.model, h.scene, h.q0, options);
  Data d0(h.model), d1(h.model);
  ForwardKinematics(h.model, d0, h.q0);
  world.Step(2000);  // 2 s
  const Eigen::VectorXd q = world.JointPositions();
  ForwardKinematics(h.model, d1, q);
  double drift = 0.0;
  for (int b = 1; b < h.model.num_bodies(); ++b)
    if (!h.model.body(b).is_object) drift = std::max(drift, (d1.X_WB[b].translation() - d0.X_WB[b].translation()).norm());
  EXPECT_LT(drift, 1e-3) << "largest link drift over 2 s (m)";
  // Objects stand still on the table.
  for (int b : world.objects()) {
    const Iso3 X = world.BodyPose(b);
    EXPECT_LT((X.translation() - d0.X_WB[b].translation()).norm(), 2e-3) << h.model.body(b).name;
    EXPECT_LT(AngleBetween(X.linear(), d0.X_WB[b].linear()), 0.01) << h.model.body(b).name;
  }
  EXPECT_NEAR(world.time(), 2.0, 1e-9);
}
INSTANTIATE_TEST_SUITE_P(World, HoldsTheStartPose,
                         testing::Values(WorldOptions::Actuation::kTorque, WorldOptions::Actuation::kServo),
                         [](const auto& param_info) {
                           return param_info.param == WorldOptions::Actuation::kTorque ? "torque" : "servo";
                         });

// The torque servo carries a grasped cup as load of the hand (the body schema says so): the
// arm holds still, and the shoulder's torque grows by the cup's gravity torque.
TEST(World, TorqueServoCarriesTheLoadOfTheBodySchema) {
  Humanoid h = test::LoadHumanoidScene();
  const int cup = h.model.BodyIndex("cup_red"), hand = h.model.BodyIndex("left_grasp");
  const int shoulder = h.model.CoordinateIndex("left_shoulder_pitch");
  Eigen::VectorXd q = h.q0;
  q[shoulder] -= 0.1;  // lift the hand with the cup a little off the table
  World world(h.model, h.scene, h.q0);
  for (int b : {h.model.BodyIndex("left_hand"), h.model.BodyIndex("left_finger_a"), h.model.BodyIndex("left_finger_b")})
    world.IgnoreContacts(b, cup);
  Data data(h.model);
  ForwardKinematics(h.model, data, world.JointPositions());
  Attach(h.model, data, cup, hand);
  world.Grasp(cup, hand);
  world.SetTargets(q);
  world.Step(500);
  const Eigen::VectorXd q_a = world.JointPositions();
  world.Step(1000);
  const Eigen::VectorXd q_b = world.JointPositions();
  Data d0(h.model), d1(h.model);
  ForwardKinematics(h.model, d0, q_a);
  ForwardKinematics(h.model, d1, q_b);
  EXPECT_LT((d1.X_WB[hand].translation() - d0.X_WB[hand].translation()).norm(), 1e-3) << "hand drift over 1 s (m)";
  EXPECT_LT(std::abs(q_b[shoulder] - q[shoulder]), 2e-3) << "shoulder vs its target (rad)";
  // Gravity torque of the cup at the shoulder: the model with and without it (same pose).
  const double measured = world.JointTorques()[shoulder];  // of the last step, at q_b
  const Eigen::VectorXd with = GravityTorques(h.model, d1, world.options().gravity);
  Detach(h.model, d1, cup);
  ForwardKinematics(h.model, d1, q_b);
  const Eigen::VectorXd without = GravityTorques(h.model, d1, world.options().gravity);
  const double load = with[shoulder] - without[shoulder];
  EXPECT_GT(std::abs(load), 0.05) << "the cup's torque at the shoulder (N m)";
  EXPECT_NEAR(measured, with[shoulder], 0.1 * std::abs(load)) << "torque applied at the shoulder (N m)";
}

// A 0.2 rad step of the left elbow settles (within 2 % of the step, 4 mrad) in less than
// 0.3 s with the default torque servo (critically damped at ω = 40 rad/s: within 2 % after
// ω t ≈ 5.8, 0.15 s; bounded by the 40 N m effort); the documented figure in sim/world.h.
TEST(World, ElbowStepResponseSettles) {
  Humanoid h = test::LoadHumanoidScene();
  World world(h.model, h.scene, h.q0);
  const int elbow = h.model.CoordinateIndex("left_elbow");
  const double start = world.JointPositions()[elbow];
  const double goal = start - 0.2;
  world.SetTarget(elbow, goal);
  double settled_at = -1.0;
  for (int k = 0; k < 1000; ++k) {
    world.Step();
    const double err = std::abs(world.JointPositions()[elbow] - goal);
    if (err > 0.004)
      settled_at = -1.0;
    else if (settled_at < 0)
      settled_at = world.time();
  }
  ASSERT_GE(settled_at, 0.0) << "never settled";
  EXPECT_LT(settled_at, 0.3);
  EXPECT_GT(settled_at, 0.005);  // a physical joint, not a teleport
}

TEST(World, GraspedCupFollowsTheHandAndStandsWhenReleased) {
  Humanoid h = test::LoadHumanoidScene();
  const int cup = h.model.BodyIndex("cup_red"), hand = h.model.BodyIndex("left_grasp");
  World world(h.model, h.scene, h.q0);
  for (int b : {h.model.BodyIndex("left_hand"), h.model.BodyIndex("left_finger_a"), h.model.BodyIndex("left_finger_b")})
    world.IgnoreContacts(b, cup);
  // Lift the cup 5 cm by the hand alone: the cup's pose in the hand is kept to 1 mm.
  // Body schema and physics together (the torque servo takes the cup's load from the schema).
  Data data(h.model);
  ForwardKinematics(h.model, data, world.JointPositions());
  Attach(h.model, data, cup, hand);
  world.Grasp(cup, hand);
  const Iso3 X_HC = world.BodyPose(hand).inverse() * world.BodyPose(cup);
  const int shoulder = h.model.CoordinateIndex("left_shoulder_pitch");
  Eigen::VectorXd q = world.JointPositions();
  const Vec3 cup_start = world.BodyPose(cup).translation();
  double worst = 0.0;
  for (int k = 0; k < 500; ++k) {
    q[shoulder] -= 0.0004;  // 0.2 rad over 0.5 s
    world.SetTargets(q);
    world.Step();
    const Iso3 X = world.BodyPose(hand).inverse() * world.BodyPose(cup);
    worst = std::max(worst, (X.translation() - X_HC.translation()).norm());
  }
  world.Step(200);
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(world.BodyPose(cup).translation().z() - cup_start.z(), 0.01);
  // Back down, release, and the cup stands on the table.
  for (int k = 0; k < 500; ++k) {
    q[shoulder] += 0.0004;
    world.SetTargets(q);
    world.Step();
  }
  world.Step(200);
  ForwardKinematics(h.model, data, world.JointPositions());
  Detach(h.model, data, cup);
  world.Release(cup);
  EXPECT_FALSE(world.IsGrasped(cup));
  world.Step(1000);
  const Iso3 X = world.BodyPose(cup);
  EXPECT_LT(AngleBetween(X.linear(), Mat3::Identity()), 5.0 * M_PI / 180.0);
  EXPECT_LT(std::abs(X.translation().z() - cup_start.z()), 3e-3);
  EXPECT_LT(world.ObjectVelocity(cup).norm(), 1e-3);
}

TEST(World, ContactEventsAndDistance) {
  Humanoid h = test::LoadHumanoidScene();
  World world(h.model, h.scene, h.q0);
  world.Step(20);
  const int cup = h.model.BodyIndex("cup_red"), table = h.model.BodyIndex("table");
  bool cup_table = false;
  for (const ContactEvent& e : world.events())
    cup_table |= e.begin && e.a == "cup_red" && e.b == "table" && e.kind == "object-table";
  EXPECT_TRUE(cup_table);
  EXPECT_LT(std::abs(world.Distance(cup, table)), 2e-3);
  const int hand = h.model.BodyIndex("left_hand");
  const double d = world.Distance(hand, cup);
  EXPECT_GT(d, 0.05);
  EXPECT_TRUE(std::isfinite(d));
}

TEST(World, BadInput) {
  Humanoid h = test::LoadHumanoidScene();
  EXPECT_THROW(World(h.model, h.scene, Eigen::VectorXd::Zero(3)), InputError);
  World world(h.model, h.scene, h.q0);
  EXPECT_THROW(world.SetTargets(Eigen::VectorXd::Zero(2)), InputError);
  Eigen::VectorXd q = h.q0;
  q[0] = NAN;
  EXPECT_THROW(world.SetTargets(q), InputError);
  EXPECT_THROW(world.Grasp(h.model.BodyIndex("left_hand"), h.model.BodyIndex("left_grasp")), InputError);
  EXPECT_THROW(world.BodyPose(0), InputError);
}

TEST(World, Deterministic) {
  Humanoid h = test::LoadHumanoidScene();
  Eigen::VectorXd q_end[2];
  for (int run = 0; run < 2; ++run) {
    World world(h.model, h.scene, h.q0);
    Eigen::VectorXd q = h.q0;
    q[h.model.CoordinateIndex("left_shoulder_pitch")] -= 0.3;
    world.SetTargets(q);
    world.Step(300);
    q_end[run] = world.JointPositions();
  }
  EXPECT_EQ(q_end[0], q_end[1]);
}

}  // namespace
}  // namespace motif::sim
