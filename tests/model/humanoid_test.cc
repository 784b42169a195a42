// The bundled humanoid (model/assets/humanoid.urdf): valid URDF, the joint names and order
// other code relies on, plausible masses and limits, a non-colliding q = 0, a coupled gripper,
// and hands that reach the objects of every bundled scene from its start configuration.
#include "model/error.h"
#include "model/kinematics.h"
#include "model/scene.h"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace motif {
namespace {

const std::vector<std::string>& ArmJoints(const std::string& side) {
  static const std::vector<std::string> suffixes = {"shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow",
                                                    "wrist_yaw",      "wrist_pitch",   "wrist_roll"};
  static std::vector<std::string> left, right;
  if (left.empty())
    for (const auto& s : suffixes) {
      left.push_back("left_" + s);
      right.push_back("right_" + s);
    }
  return side == "left" ? left : right;
}

std::vector<std::string> ExpectedCoordinates(bool with_mimic) {
  std::vector<std::string> names = {"base_x", "base_y", "base_yaw", "torso_yaw", "torso_pitch", "head_pan", "head_tilt"};
  for (const char* side : {"left", "right"}) {
    for (const auto& j : ArmJoints(side)) names.push_back(j);
    names.push_back(std::string(side) + "_gripper");
    if (with_mimic) names.push_back(std::string(side) + "_gripper_mimic");
  }
  return names;
}

Model Humanoid() { return LoadUrdf(DefaultRobotPath()); }

TEST(Humanoid, PassesCheckUrdf) {
  if (!std::filesystem::exists("/usr/bin/check_urdf")) GTEST_SKIP() << "check_urdf (liburdfdom-tools) not installed";
  const std::string cmd = "/usr/bin/check_urdf '" + DefaultRobotPath() + "' 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), pipe)) out += buf.data();
  const int status = ::pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status)) << out;
  EXPECT_EQ(WEXITSTATUS(status), 0) << out;
  EXPECT_NE(out.find("Successfully Parsed XML"), std::string::npos) << out;
  EXPECT_NE(out.find("root Link: world"), std::string::npos) << out;
}

TEST(Humanoid, JointNamesAndDocumentOrder) {
  const Model model = Humanoid();
  EXPECT_EQ(model.body(0).name, "world");
  const std::vector<std::string> expected = ExpectedCoordinates(false);
  ASSERT_EQ(model.nq(), static_cast<int>(expected.size()));
  for (int i = 0; i < model.nq(); ++i) EXPECT_EQ(model.coordinate(i).name, expected[i]) << "coordinate " << i;

  LoadOptions kdl;
  kdl.couple_mimic = false;
  const Model uncoupled = LoadUrdf(DefaultRobotPath(), kdl);
  const std::vector<std::string> all = ExpectedCoordinates(true);
  ASSERT_EQ(uncoupled.nq(), static_cast<int>(all.size()));
  for (int i = 0; i < uncoupled.nq(); ++i) EXPECT_EQ(uncoupled.coordinate(i).name, all[i]) << "coordinate " << i;
}

TEST(Humanoid, LinksAndJointTypes) {
  const Model model = Humanoid();
  auto parent_of = [&](const std::string& link) { return model.body(model.body(model.BodyIndex(link)).parent).name; };
  auto joint_of = [&](const std::string& link) -> const Joint& { return model.body(model.BodyIndex(link)).joint; };
  // The planar base chain.
  EXPECT_EQ(parent_of("base_x_link"), "world");
  EXPECT_EQ(parent_of("base_y_link"), "base_x_link");
  EXPECT_EQ(parent_of("base_link"), "base_y_link");
  EXPECT_EQ(joint_of("base_x_link").type, JointType::kPrismatic);
  EXPECT_TRUE(joint_of("base_x_link").axis.isApprox(Vec3::UnitX()));
  EXPECT_EQ(joint_of("base_y_link").type, JointType::kPrismatic);
  EXPECT_TRUE(joint_of("base_y_link").axis.isApprox(Vec3::UnitY()));
  EXPECT_EQ(joint_of("base_link").type, JointType::kRevolute);
  EXPECT_TRUE(joint_of("base_link").axis.isApprox(Vec3::UnitZ()));
  // Torso and head.
  EXPECT_EQ(joint_of("torso_lower").name, "torso_yaw");
  EXPECT_EQ(joint_of("torso").name, "torso_pitch");
  EXPECT_EQ(parent_of("torso"), "torso_lower");
  EXPECT_EQ(joint_of("neck").name, "head_pan");
  EXPECT_EQ(joint_of("head").name, "head_tilt");
  EXPECT_EQ(parent_of("head_camera"), "head");
  EXPECT_FALSE(joint_of("head_camera").moving());
  for (const char* side : {"left", "right"}) {
    const std::string s = side;
    SCOPED_TRACE(s);
    EXPECT_EQ(joint_of(s + "_hand").name, s + "_wrist_roll");
    EXPECT_EQ(parent_of(s + "_grasp"), s + "_hand");
    EXPECT_FALSE(joint_of(s + "_grasp").moving());
    EXPECT_EQ(parent_of(s + "_finger_a"), s + "_hand");
    EXPECT_EQ(parent_of(s + "_finger_b"), s + "_hand");
    EXPECT_EQ(joint_of(s + "_finger_a").name, s + "_gripper");
    EXPECT_EQ(joint_of(s + "_finger_a").type, JointType::kPrismatic);
    EXPECT_EQ(joint_of(s + "_finger_b").name, s + "_gripper_mimic");
    EXPECT_EQ(joint_of(s + "_finger_b").type, JointType::kPrismatic);
    for (const auto& j : ArmJoints(s)) EXPECT_EQ(model.coordinate(model.CoordinateIndex(j)).type, JointType::kRevolute) << j;
  }
  // The camera looks along its +x axis: horizontally forward at q = 0, from head height.
  Data data(model);
  ForwardKinematics(model, data, Eigen::VectorXd::Zero(model.nq()));
  const Iso3& X_WC = data.X_WB[model.BodyIndex("head_camera")];
  EXPECT_TRUE(X_WC.linear().col(0).isApprox(Vec3::UnitX()));
  EXPECT_GT(X_WC.translation().z(), 1.1);
}

TEST(Humanoid, TwoSevenDofArms) {
  const Model model = Humanoid();
  for (const char* side : {"left", "right"}) {
    const std::string s = side;
    // Coordinates between the torso and the hand, in chain order.
    std::vector<std::string> chain;
    const int torso = model.BodyIndex("torso");
    for (int b : model.support(model.BodyIndex(s + "_hand")))
      if (!model.IsAncestor(b, torso)) chain.push_back(model.body(b).joint.name);
    EXPECT_EQ(chain, ArmJoints(s));
  }
}

TEST(Humanoid, MassAndInertias) {
  const Model model = Humanoid();
  const double mass = model.RobotMass();
  EXPECT_GE(mass, 40.0);
  EXPECT_LE(mass, 60.0);
  for (const Body& b : model.bodies()) {
    if (b.inertial.mass == 0.0) {
      EXPECT_TRUE(b.collisions.empty()) << b.name << ": a body with geometry needs mass";
      continue;
    }
    SCOPED_TRACE(b.name);
    const Mat3& I = b.inertial.inertia;
    EXPECT_TRUE(I.isApprox(I.transpose()));
    const Eigen::Vector3d e = Eigen::SelfAdjointEigenSolver<Mat3>(I).eigenvalues();
    EXPECT_GT(e.minCoeff(), 0.0);
    EXPECT_LE(e[2], e[0] + e[1] + 1e-12) << "triangle inequality of principal moments";
    for (const Geometry& g : b.collisions)
      EXPECT_TRUE(g.kind == Geometry::Kind::kBox || g.kind == Geometry::Kind::kSphere ||
                  g.kind == Geometry::Kind::kCylinder)
          << "collision geometry must be primitives";
  }
  // The arms, head and torso carry geometry of their own.
  for (const char* link : {"torso", "head", "left_upper_arm", "left_forearm", "left_hand", "right_forearm", "base_link"})
    EXPECT_FALSE(model.body(model.BodyIndex(link)).collisions.empty()) << link;
  EXPECT_GE(model.body(model.BodyIndex("torso")).collisions.size(), 3u);
  EXPECT_GE(model.body(model.BodyIndex("left_forearm")).collisions.size(), 2u);
}

TEST(Humanoid, EveryMovingJointHasLimitsAroundZero) {
  const Model model = Humanoid();
  int moving = 0;
  for (const Body& b : model.bodies()) {
    const Joint& j = b.joint;
    if (!j.moving()) continue;
    ++moving;
    SCOPED_TRACE(j.name);
    EXPECT_NE(j.type, JointType::kContinuous);
    EXPECT_LE(j.lower, 0.0);
    EXPECT_GE(j.upper, 0.0);
    EXPECT_LT(j.lower, j.upper);
    EXPECT_GT(j.velocity, 0.0);
    EXPECT_GT(j.effort, 0.0);
  }
  EXPECT_EQ(moving, 25);
}

// The elbow bends one way only: over its whole range the forearm is flexed (never straight,
// never hyperextended) about the same side.
TEST(Humanoid, ElbowsBendOneWay) {
  const Model model = Humanoid();
  Data data(model);
  for (const char* side : {"left", "right"}) {
    const std::string s = side;
    const int e = model.CoordinateIndex(s + "_elbow");
    const int upper = model.BodyIndex(s + "_upper_arm"), fore = model.BodyIndex(s + "_forearm"),
              wrist = model.BodyIndex(s + "_wrist");
    for (double t = 0.0; t <= 1.0; t += 0.05) {
      Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
      q[e] = model.coordinate(e).lower + t * (model.coordinate(e).upper - model.coordinate(e).lower);
      ForwardKinematics(model, data, q);
      const Vec3 u = data.X_WB[fore].translation() - data.X_WB[upper].translation();
      const Vec3 v = data.X_WB[wrist].translation() - data.X_WB[fore].translation();
      const double flexion = std::atan2(u.cross(v).dot(-data.a_WJ[fore]), u.dot(v));
      EXPECT_GT(flexion, 0.02) << s << " elbow at " << q[e];
      EXPECT_LT(flexion, 2.8) << s << " elbow at " << q[e];
    }
  }
}

TEST(Humanoid, GripperMimicIsCoupled) {
  const Model model = Humanoid();
  for (const char* side : {"left", "right"}) {
    const std::string s = side;
    EXPECT_EQ(model.FindCoordinate(s + "_gripper_mimic"), -1);
    const Joint& mimic = model.body(model.BodyIndex(s + "_finger_b")).joint;
    EXPECT_EQ(mimic.mimic_of, s + "_gripper");
    EXPECT_DOUBLE_EQ(mimic.multiplier, 1.0);
    EXPECT_EQ(mimic.q_index, model.CoordinateIndex(s + "_gripper"));
    // Opening the gripper moves both fingers apart symmetrically about the grasp frame.
    Data data(model);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
    const int a = model.BodyIndex(s + "_finger_a"), b = model.BodyIndex(s + "_finger_b");
    ForwardKinematics(model, data, q);
    const double closed = (data.X_WB[a].translation() - data.X_WB[b].translation()).norm();
    q[model.CoordinateIndex(s + "_gripper")] = 0.03;
    ForwardKinematics(model, data, q);
    const double open = (data.X_WB[a].translation() - data.X_WB[b].translation()).norm();
    EXPECT_NEAR(open - closed, 0.06, 1e-12);
    const Iso3 X_GW = data.X_WB[model.BodyIndex(s + "_grasp")].inverse();
    const Vec3 pa = X_GW * data.X_WB[a].translation(), pb = X_GW * data.X_WB[b].translation();
    EXPECT_NEAR(pa.y(), -pb.y(), 1e-12);
    EXPECT_GT(pa.y(), 0.0) << "grasp frame y points towards finger_a";
  }
}

// ---- collisions at the start pose (FCL, signed distance) ----

std::shared_ptr<fcl::CollisionGeometryd> FclShape(const Geometry& g) {
  switch (g.kind) {
    case Geometry::Kind::kBox: return std::make_shared<fcl::Boxd>(g.size.x(), g.size.y(), g.size.z());
    case Geometry::Kind::kSphere: return std::make_shared<fcl::Sphered>(g.size.x());
    case Geometry::Kind::kCylinder: return std::make_shared<fcl::Cylinderd>(g.size.x(), g.size.y());
    case Geometry::Kind::kCapsule: return std::make_shared<fcl::Capsuled>(g.size.x(), g.size.y());
    case Geometry::Kind::kMesh: break;
  }
  return nullptr;
}

double Distance(const Geometry& ga, const Iso3& X_WA, const Geometry& gb, const Iso3& X_WB) {
  const auto a = FclShape(ga), b = FclShape(gb);
  fcl::CollisionObjectd oa(a, fcl::Transform3d(X_WA * ga.X_BG)), ob(b, fcl::Transform3d(X_WB * gb.X_BG));
  fcl::DistanceRequestd request;
  request.gjk_solver_type = fcl::GST_LIBCCD;
  request.enable_signed_distance = true;
  fcl::DistanceResultd result;
  fcl::distance(&oa, &ob, request, result);
  return result.min_distance;
}

// Smallest distance between the geometry of bodies i and j at the poses of `data`.
double BodyDistance(const Model& model, const Data& data, int i, int j) {
  double d = std::numeric_limits<double>::infinity();
  for (const Geometry& ga : model.body(i).collisions)
    for (const Geometry& gb : model.body(j).collisions)
      d = std::min(d, Distance(ga, data.X_WB[i], gb, data.X_WB[j]));
  return d;
}

TEST(Humanoid, NoSelfCollisionAtZero) {
  const Model model = Humanoid();
  Data data(model);
  ForwardKinematics(model, data, Eigen::VectorXd::Zero(model.nq()));
  int pairs = 0;
  for (int i = 1; i < model.num_bodies(); ++i)
    for (int j = i + 1; j < model.num_bodies(); ++j) {
      if (model.body(i).collisions.empty() || model.body(j).collisions.empty()) continue;
      if (model.body(i).parent == j || model.body(j).parent == i) continue;  // joined by a joint
      ++pairs;
      EXPECT_GT(BodyDistance(model, data, i, j), 0.004) << model.body(i).name << " / " << model.body(j).name;
    }
  EXPECT_GT(pairs, 100);
}

TEST(Humanoid, StartPoseClearOfEverySceneObject) {
  for (const char* name : {"stack_left", "stack_obstacle", "rotate_box", "bimanual_stack"}) {
    SCOPED_TRACE(name);
    Model model = Humanoid();
    const int robot_bodies = model.num_bodies();
    const Scene scene = LoadScene(SceneDirectory() + "/" + name + ".json");
    AddScene(model, scene);
    Data data(model);
    ForwardKinematics(model, data, SceneStartConfiguration(model, scene));
    for (int i = 1; i < robot_bodies; ++i)
      for (int j = robot_bodies; j < model.num_bodies(); ++j)
        if (!model.body(i).collisions.empty()) {
          EXPECT_GT(BodyDistance(model, data, i, j), 0.01) << model.body(i).name << " / " << model.body(j).name;
        }
    // Scene objects do not overlap one another except where they rest on each other.
    for (int i = robot_bodies; i < model.num_bodies(); ++i)
      for (int j = i + 1; j < model.num_bodies(); ++j)
        EXPECT_GT(BodyDistance(model, data, i, j), -1e-6) << model.body(i).name << " / " << model.body(j).name;
  }
}

// ---- reach: damped least-squares IK of one arm only (base, torso and head stay) ----

// Moves `side`'s grasp frame onto X_target: position and orientation, or with `about_x_free`
// only the direction of the grasp x axis (a side grasp of an upright cylinder works at any
// angle about the cylinder's axis, which is the grasp frame's x axis). Updates q; returns
// the final position error and, in *angle_error, the orientation error (rad).
double ReachWithArm(const Model& model, const std::string& side, const Iso3& X_target, bool about_x_free,
                    Eigen::VectorXd& q, double* angle_error) {
  Data data(model);
  std::vector<int> cols;
  for (const auto& j : ArmJoints(side)) cols.push_back(model.CoordinateIndex(j));
  const int grasp = model.BodyIndex(side + "_grasp");
  Eigen::MatrixXd J(6, model.nq()), Ja(6, 7);
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  double pos_err = 0.0, ang_err = 0.0;
  for (int it = 0; it < 3000; ++it) {
    ForwardKinematics(model, data, q);
    const Iso3& X = data.X_WB[grasp];
    BodyJacobian(model, data, grasp, J);
    for (int k = 0; k < 7; ++k) Ja.col(k) = J.col(cols[k]);
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = X_target.translation() - X.translation();
    if (about_x_free) {
      const Vec3 x = X.linear().col(0), x_target = X_target.linear().col(0);
      const Vec3 c = x.cross(x_target);
      e.tail<3>() = std::atan2(c.norm(), x.dot(x_target)) * (c.norm() > 1e-12 ? Vec3(c.normalized()) : Vec3::Zero());
      // Rotation about x itself is free: keep only the angular rows across x.
      const Mat3 P = Mat3::Identity() - x * x.transpose();
      Ja.bottomRows<3>() = P * Ja.bottomRows<3>();
    } else {
      const Eigen::AngleAxisd aa(X_target.linear() * X.linear().transpose());
      e.tail<3>() = aa.angle() * aa.axis();
    }
    pos_err = e.head<3>().norm();
    ang_err = e.tail<3>().norm();
    if (pos_err < 1e-4 && ang_err < 1e-3) break;
    // Bounded task-space step, damped pseudo-inverse.
    e.head<3>() *= std::min(1.0, 0.05 / std::max(pos_err, 1e-12));
    e.tail<3>() *= std::min(1.0, 0.2 / std::max(ang_err, 1e-12));
    const Eigen::Matrix<double, 6, 6> A = Ja * Ja.transpose() + 1e-4 * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::VectorXd dq = Ja.transpose() * A.ldlt().solve(e);
    for (int k = 0; k < 7; ++k) q[cols[k]] = std::clamp(q[cols[k]] + dq[k], lo[cols[k]], hi[cols[k]]);
  }
  if (angle_error) *angle_error = ang_err;
  return pos_err;
}

struct ReachCase {
  const char* scene;
  const char* side;
  const char* object;
  Vec3 offset;          // added to the object's grasp position, in the object's frame
  bool about_x_free;    // upright cylinder: any angle about its axis will do
};

TEST(Humanoid, HandsReachTheSceneObjectsFromTheStartPose) {
  const ReachCase cases[] = {
      {"stack_left", "left", "cup_red", Vec3::Zero(), false},
      {"stack_left", "left", "cup_blue", Vec3(0, 0, 0.12), true},  // L1 held on top of L2
      {"stack_obstacle", "left", "cup_red", Vec3::Zero(), false},
      {"stack_obstacle", "left", "cup_blue", Vec3(0, 0, 0.12), true},
      {"rotate_box", "left", "cylinder_green", Vec3::Zero(), false},
      {"rotate_box", "left", "box_yellow", Vec3::Zero(), false},
      {"rotate_box", "left", "box_yellow", Vec3(0, 0.13, 0.03), true},  // L1 put down beside L2
      {"bimanual_stack", "right", "cup_blue", Vec3::Zero(), false},
      {"bimanual_stack", "right", "cup_blue", Vec3(0.04, 0.34, 0), true},  // put down in front of the robot
      {"bimanual_stack", "left", "cup_red", Vec3::Zero(), false},
      {"bimanual_stack", "left", "cup_blue", Vec3(0.04, 0.34, 0.12), true},  // stack L1 on it there
  };
  for (const ReachCase& c : cases) {
    SCOPED_TRACE(std::string(c.scene) + ": " + c.side + " hand to " + c.object);
    Model model = Humanoid();
    const Scene scene = LoadScene(SceneDirectory() + "/" + c.scene + ".json");
    AddScene(model, scene);
    Data data(model);
    Eigen::VectorXd q = SceneStartConfiguration(model, scene);
    ForwardKinematics(model, data, q);
    const int object = model.BodyIndex(c.object);
    ASSERT_TRUE(model.body(object).X_BGrasp.has_value());
    Iso3 X_OGrasp = *model.body(object).X_BGrasp;
    X_OGrasp.translation() += c.offset;
    const Iso3 X_target = data.X_WB[object] * X_OGrasp;
    // Plain distance first: the target is within 90 % of the stretched arm from the shoulder.
    const Vec3 p_S = data.X_WB[model.BodyIndex(std::string(c.side) + "_shoulder")].translation();
    const Vec3 p_E = data.X_WB[model.BodyIndex(std::string(c.side) + "_forearm")].translation();
    const Vec3 p_G = data.X_WB[model.BodyIndex(std::string(c.side) + "_grasp")].translation();
    const double reach = (p_E - p_S).norm() + (p_G - p_E).norm();
    EXPECT_LT((X_target.translation() - p_S).norm(), 0.9 * reach);
    double angle = 0.0;
    const double err = ReachWithArm(model, c.side, X_target, c.about_x_free, q, &angle);
    EXPECT_LT(err, 1e-3);
    EXPECT_LT(angle, 1e-2);
    // ... without putting the arm through the table.
    ForwardKinematics(model, data, q);
    const int table = model.BodyIndex("table");
    for (int b = 1; b < model.num_bodies(); ++b) {
      if (model.body(b).is_object || model.body(b).collisions.empty()) continue;
      EXPECT_GT(BodyDistance(model, data, b, table), 0.0) << model.body(b).name;
    }
    if (std::getenv("MOTIF_PRINT_REACH")) {
      std::printf("%s %s -> %s: target %.3f %.3f %.3f, shoulder distance %.3f of %.3f; q:", c.scene, c.side, c.object,
                  X_target.translation().x(), X_target.translation().y(), X_target.translation().z(),
                  (X_target.translation() - p_S).norm(), reach);
      for (const auto& j : ArmJoints(c.side)) std::printf(" %.2f", q[model.CoordinateIndex(j)]);
      std::printf("\n");
    }
  }
}

TEST(Humanoid, BimanualL2StartsOutOfTheLeftHandsReach) {
  Model model = Humanoid();
  const Scene scene = LoadScene(SceneDirectory() + "/bimanual_stack.json");
  AddScene(model, scene);
  Data data(model);
  ForwardKinematics(model, data, SceneStartConfiguration(model, scene));
  const Vec3 p_S = data.X_WB[model.BodyIndex("left_shoulder")].translation();
  const Vec3 p_E = data.X_WB[model.BodyIndex("left_forearm")].translation();
  const Vec3 p_G = data.X_WB[model.BodyIndex("left_grasp")].translation();
  const double reach = (p_E - p_S).norm() + (p_G - p_E).norm();
  const int blue = model.BodyIndex("cup_blue");
  const Vec3 p_blue = (data.X_WB[blue] * *model.body(blue).X_BGrasp).translation();
  EXPECT_GT((p_blue - p_S).norm(), reach) << "the right hand has to fetch it";
}

}  // namespace
}  // namespace motif
