// The movement layer without JSON: robot descriptions, a robot loaded once and shared, a spec
// built in code giving the regression's costs, hands by description name, locked joints.
#include "model/error.h"
#include "model/kinematics.h"
#include "solver/learning/primitive.h"
#include "solver/movement/movement.h"
#include "solver/movement/robot_description.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

namespace motif::movement {
namespace {

std::string Source(const std::string& rel) { return std::string(MOTIF_SOURCE_DIR) + "/" + rel; }

std::shared_ptr<const Robot> Humanoid() {
  static const auto robot = LoadRobot(DefaultRobotDescriptionPath());
  return robot;
}

MovementSpec StackSpec(const std::string& scene = "stack_left") {
  MovementSpec s;
  s.name = scene;
  s.robot = Humanoid();
  s.scene = LoadScene(Source("model/assets/scenes/" + scene + ".json"));
  s.primitive = learning::LoadPrimitive(Source("service/requests/stack.primitive.json"));
  return s;
}

void ExpectInputError(const std::function<void()>& f, const std::string& must_mention) {
  try {
    f();
    ADD_FAILURE() << "no InputError (expected one naming '" << must_mention << "')";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(must_mention), std::string::npos) << e.what();
  }
}

TEST(RobotDescription, HumanoidIsData) {
  const Robot& r = *Humanoid();
  EXPECT_EQ(r.description.name, "humanoid");
  ASSERT_EQ(r.description.hands.size(), 2u);
  EXPECT_EQ(r.description.hands[0].name, "left");
  EXPECT_EQ(r.model.body(r.HandBody("left")).name, "left_grasp");
  EXPECT_EQ(r.model.body(r.HandBody("right")).name, "right_grasp");
  EXPECT_EQ(r.description.head_camera, "head_camera");
  EXPECT_EQ(r.description.base_joints.size(), 3u);
  ExpectInputError([&] { r.HandBody("third"); }, "third");
}

TEST(RobotDescription, BadDescriptionsAreNamed) {
  const std::string dir = std::filesystem::path(DefaultRobotDescriptionPath()).parent_path().string();
  auto parse = [&](const std::string& text) { return LoadRobot(ParseRobotDescription(text, "bad.json", dir)); };
  ExpectInputError([&] { parse(R"({"urdf": "../humanoid.urdf", "hands": []})"); }, "format");
  ExpectInputError([&] { parse(R"({"format": "motif.robot/1", "urdf": "../humanoid.urdf", "hands": []})"); }, "hands");
  ExpectInputError(
      [&] {
        parse(R"({"format": "motif.robot/1", "urdf": "../humanoid.urdf",
                  "hands": [{"name": "left", "grasp_frame": "left_pinky"}]})");
      },
      "left_pinky");
  ExpectInputError(
      [&] {
        parse(R"({"format": "motif.robot/1", "urdf": "../humanoid.urdf",
                  "hands": [{"name": "left", "grasp_frame": "left_grasp"}], "locked_joints": ["left_knee"]})");
      },
      "left_knee");
  ExpectInputError(
      [&] {
        parse(R"({"format": "motif.robot/1", "urdf": "../humanoid.urdf", "handz": 1,
                  "hands": [{"name": "left", "grasp_frame": "left_grasp"}]})");
      },
      "handz");
  ExpectInputError([&] { parse(R"({"format": "motif.robot/1", "urdf": "../nothing.urdf",
                                   "hands": [{"name": "left", "grasp_frame": "left_grasp"}]})"); },
                   "nothing.urdf");
  // Hands' reach and added frames (H1's handless arms, robot_description.h).
  ExpectInputError([&] { parse(R"({"format": "motif.robot/1", "urdf": "../humanoid.urdf",
                                   "hands": [{"name": "left", "grasp_frame": "left_grasp", "reach": "wave"}]})"); },
                   "wave");
  ExpectInputError([&] { parse(R"({"format": "motif.robot/1", "urdf": "../humanoid.urdf",
                                   "frames": [{"name": "tip", "parent": "left_elbow_pad"}],
                                   "hands": [{"name": "left", "grasp_frame": "tip"}]})"); },
                   "left_elbow_pad");
  ExpectInputError([&] { parse(R"({"format": "motif.robot/1", "urdf": "../humanoid.urdf",
                                   "frames": [{"name": "left_hand", "parent": "left_forearm"}],
                                   "hands": [{"name": "left", "grasp_frame": "left_grasp"}]})"); },
                   "already has a body");
  ExpectInputError([&] { parse(R"({"format": "motif.robot/1", "urdf": "../humanoid.urdf",
                                   "frames": [{"name": "tip", "parent": "left_forearm", "xyz": [0, 0]}],
                                   "hands": [{"name": "left", "grasp_frame": "tip"}]})"); },
                   "xyz");
}

TEST(RobotDescription, FramesAreAddedAndReachIsRead) {
  const std::string dir = std::filesystem::path(DefaultRobotDescriptionPath()).parent_path().string();
  const auto robot = LoadRobot(ParseRobotDescription(R"({"format": "motif.robot/1", "urdf": "../humanoid.urdf",
      "frames": [{"name": "left_tip", "parent": "left_forearm", "xyz": [0.1, 0, 0], "rpy": [0, 1.5707963267948966, 0]}],
      "hands": [{"name": "left", "grasp_frame": "left_tip", "reach": "position_axis"}, {"name": "right", "grasp_frame": "right_grasp"}]})",
                                                     "tip.json", dir));
  EXPECT_EQ(robot->description.hands[0].reach, HandReach::kPositionAxis);
  EXPECT_EQ(robot->description.hands[1].reach, HandReach::kPose);
  const int tip = robot->HandBody("left");
  EXPECT_EQ(robot->model.body(tip).name, "left_tip");
  EXPECT_EQ(robot->model.body(robot->model.body(tip).parent).name, "left_forearm");
  Data data(robot->model);
  ForwardKinematics(robot->model, data, Eigen::VectorXd::Zero(robot->model.nq()));
  const int forearm = robot->model.BodyIndex("left_forearm");
  const Iso3 X = data.X_WB[forearm].inverse() * data.X_WB[tip];
  EXPECT_LT((X.translation() - Vec3(0.1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((X.linear() * Vec3::UnitZ() - Vec3::UnitX()).norm(), 1e-12);  // z along the forearm's x
}

TEST(Movement, SharedRobotIsNotModified) {
  const auto robot = Humanoid();
  const int bodies = robot->model.num_bodies();
  Movement a(StackSpec("stack_left"));
  Movement b(StackSpec("stack_obstacle"));
  EXPECT_EQ(robot->model.num_bodies(), bodies);  // scenes went into each movement's own copy
  EXPECT_GT(a.model().num_bodies(), bodies);
  EXPECT_EQ(a.model().body(a.hand()).name, "left_grasp");
  EXPECT_EQ(a.model().body(a.l1()).name, "cup_red");
  EXPECT_EQ(a.model().body(a.l2()).name, "cup_blue");
  EXPECT_TRUE(a.model().IsAncestor(a.hand(), a.l1()));  // L1 in the hand
  EXPECT_FALSE(robot->model.FindBody("cup_red") >= 0);
}

TEST(Movement, SpecBuiltInCodeGivesTheRegressionCosts) {
  // The golden file was made through the JSON front end; the same movement built from a spec
  // in code must give the same cost terms at the primitive mean.
  std::ifstream in(Source("tests/data/golden/movement_costs.json"));
  const nlohmann::json golden = nlohmann::json::parse(in);
  MovementSpec spec = StackSpec("stack_obstacle");
  Movement m(spec);
  const auto breakdown = m.problem().Breakdown(m.problem().initial());
  const nlohmann::json& g = golden["stack_obstacle"]["costs_at_mean"];
  ASSERT_EQ(breakdown.size(), g.size());
  for (const auto& [term, value] : breakdown)
    EXPECT_NEAR(value, g[term].get<double>(), 1e-9 * std::max(1.0, std::abs(g[term].get<double>()))) << term;
  EXPECT_LT(m.prepare_error(), kPrepareTolerance);
  EXPECT_FALSE(m.clearance_pairs().empty());
}

TEST(Movement, RightHandByDescriptionName) {
  MovementSpec spec = StackSpec();
  spec.hand = "right";
  Movement m(spec);
  EXPECT_EQ(m.model().body(m.hand()).name, "right_grasp");
  EXPECT_TRUE(m.model().IsAncestor(m.hand(), m.l1()));
}

TEST(Movement, LockedJointsDoNotMove) {
  MovementSpec spec = StackSpec();
  spec.lock = {"base_x", "base_y", "base_yaw", "torso_yaw"};
  Movement m(spec);
  const opt::MovementEvaluation e = m.problem().EvaluateDetailed(m.problem().initial());
  for (const std::string& j : spec.lock) {
    const int i = m.model().CoordinateIndex(j);
    const double travel = (e.rollout.q.row(i).array() - e.rollout.q(i, 0)).abs().maxCoeff();
    EXPECT_LT(travel, 1e-5) << j;
  }
  // Unlocked joints still move (the movement is carried out).
  const int elbow = m.model().CoordinateIndex("left_elbow");
  EXPECT_GT((e.rollout.q.row(elbow).array() - e.rollout.q(elbow, 0)).abs().maxCoeff(), 1e-2);
  spec.lock = {"left_knee"};
  ExpectInputError([&] { Movement bad(spec); }, "left_knee");
}

TEST(Movement, BadSpecsAreNamed) {
  MovementSpec spec = StackSpec();
  spec.primitive.duration = 1e-9;  // the effective duration is checked
  ExpectInputError([&] { Movement m(spec); }, "duration");
  spec = StackSpec();
  spec.viapoints = 0;
  ExpectInputError([&] { Movement m(spec); }, "viapoints");
  spec = StackSpec();
  spec.hand = "tail";
  ExpectInputError([&] { Movement m(spec); }, "tail");
}

}  // namespace
}  // namespace motif::movement
