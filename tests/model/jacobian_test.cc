// Body, point, rotational and centre-of-mass Jacobians against central finite differences of
// forward kinematics (tests/support/jacobian_checks.h), in seeded random configurations:
// a small robot built with Model::AddBody (prismatic, continuous, branching, mimic joints,
// carried and free objects), a URDF with mimic joints (coupled and as independent
// coordinates), and the bundled humanoid. Baxter is in tests/robots/baxter_jacobian_test.cc.
#include "model/error.h"
#include "model/kinematics.h"
#include "model/model.h"
#include "support/jacobian_checks.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace motif {
namespace {

Iso3 Pose(const Vec3& p, const Vec3& rpy) {
  Iso3 X = Iso3::Identity();
  X.linear() = (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
                   .toRotationMatrix();
  X.translation() = p;
  return X;
}

Body MakeBody(const std::string& name, int parent, const std::string& joint, JointType type, const Iso3& X_PJ,
              const Vec3& axis, double lower, double upper, double mass, const Vec3& com) {
  Body b;
  b.name = name;
  b.parent = parent;
  b.joint.name = joint;
  b.joint.type = type;
  b.joint.X_PJ = X_PJ;
  b.joint.axis = axis;
  b.joint.lower = lower;
  b.joint.upper = upper;
  b.inertial.mass = mass;
  b.inertial.com = com;
  b.inertial.inertia = 0.01 * Mat3::Identity();
  return b;
}

// A branching arm on a prismatic slider, with a revolute mimic and a prismatic mimic, a
// carried object (counts for the COM) and a free object on the world (does not).
Model BuildCodeRobot() {
  Model m;
  m.set_name("code_robot");
  const double inf = std::numeric_limits<double>::infinity();
  // Non-unit axes on purpose: AddBody normalises them.
  const int slider = m.AddBody(MakeBody("slider", 0, "slide", JointType::kPrismatic,
                                        Pose({0.1, -0.05, 0.2}, {0.1, -0.2, 0.3}), {1, 2, 0}, -0.4, 0.5, 3.0,
                                        {0.02, 0, 0.05}));
  const int turret = m.AddBody(MakeBody("turret", slider, "turn", JointType::kRevolute,
                                        Pose({0, 0, 0.15}, {0.3, 0, 0}), {0, 0, 1}, -2.5, 2.5, 1.5, {0, 0.01, 0.1}));
  const int upper = m.AddBody(MakeBody("upper", turret, "shoulder", JointType::kRevolute,
                                       Pose({0.05, 0, 0.3}, {0, 0.2, -0.4}), {0, 2, 0}, -1.5, 1.2, 1.2,
                                       {0.15, 0, 0}));
  const int fore = m.AddBody(MakeBody("fore", upper, "roll", JointType::kContinuous,
                                      Pose({0.3, 0.02, 0}, {0, 0, 0.5}), {1, 0, 0}, -inf, inf, 0.8, {0.1, 0, 0.01}));
  Body wrist = MakeBody("wrist", fore, "wrist_mimic", JointType::kRevolute, Pose({0.25, 0, 0}, {-0.3, 0.1, 0}),
                        {0, 1, 1}, -3, 3, 0.4, {0.03, 0.01, 0});
  wrist.joint.mimic_of = "turn";
  wrist.joint.multiplier = -0.7;
  wrist.joint.offset = 0.25;
  const int wrist_i = m.AddBody(wrist);
  Body finger = MakeBody("finger", wrist_i, "finger_mimic", JointType::kPrismatic, Pose({0.05, 0.02, 0}, {0, 0, 0}),
                         {0, 1, 0}, -1, 1, 0.05, {0, 0.01, 0});
  finger.joint.mimic_of = "slide";
  finger.joint.multiplier = 0.5;
  finger.joint.offset = 0.01;
  m.AddBody(finger);
  const int tool = m.AddBody(MakeBody("tool", wrist_i, "tool_fixed", JointType::kFixed,
                                      Pose({0.12, 0, 0.03}, {0.4, -0.1, 0.2}), {0, 0, 1}, 0, 0, 0.0, Vec3::Zero()));
  // A second branch on the turret.
  m.AddBody(MakeBody("side", turret, "side_tilt", JointType::kRevolute, Pose({0, 0.1, 0.1}, {0, 0, 1.0}), {1, 0, 1},
                     -1, 1, 0.6, {0, 0.05, 0}));
  Body cup = MakeBody("cup", tool, "cup_fixed", JointType::kFixed, Pose({0.02, 0, 0.05}, {0, 0, 0}), {0, 0, 1}, 0, 0,
                      0.3, {0, 0, 0.04});
  cup.is_object = true;
  m.AddBody(cup);
  Body table = MakeBody("table", 0, "table_fixed", JointType::kFixed, Pose({1, 0, 0.4}, {0, 0, 0.2}), {0, 0, 1}, 0, 0,
                        20.0, {0, 0, 0});
  table.is_object = true;
  m.AddBody(table);
  return m;
}

TEST(JacobianTest, CodeRobotHasTheExpectedCoordinates) {
  const Model m = BuildCodeRobot();
  ASSERT_EQ(m.nq(), 5);  // slide, turn, shoulder, roll, side_tilt; the two mimic joints have none
  EXPECT_EQ(m.coordinate(0).name, "slide");
  EXPECT_EQ(m.FindCoordinate("wrist_mimic"), -1);
  EXPECT_EQ(m.body(m.FindBody("wrist")).joint.q_index, m.FindCoordinate("turn"));
  EXPECT_EQ(m.body(m.FindBody("finger")).joint.q_index, m.FindCoordinate("slide"));
}

TEST(JacobianTest, CodeRobotMatchesFiniteDifferences) {
  const Model m = BuildCodeRobot();
  test::ExpectJacobiansMatchInRandomConfigurations(m, 20240601u, 8);
}

TEST(JacobianTest, CodeRobotMimicJointMovesWithItsMaster) {
  const Model m = BuildCodeRobot();
  Data d(m);
  std::mt19937 rng(7);
  const Eigen::VectorXd q = test::RandomConfiguration(m, rng);
  ForwardKinematics(m, d, q);
  const int wrist = m.FindBody("wrist"), finger = m.FindBody("finger");
  EXPECT_NEAR(d.joint_value[wrist], -0.7 * q[m.FindCoordinate("turn")] + 0.25, 1e-15);
  EXPECT_NEAR(d.joint_value[finger], 0.5 * q[m.FindCoordinate("slide")] + 0.01, 1e-15);
}

// Links a..f; the mimic joints appear in the document before their masters and before the
// joints that make their parent links reachable.
constexpr const char* kMimicUrdf = R"(<?xml version="1.0"?>
<robot name="mimic_arm">
  <link name="base"><inertial><mass value="4"/><origin xyz="0 0 0.05"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="column"><inertial><mass value="2"/><origin xyz="0 0 0.2"/>
    <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/></inertial></link>
  <link name="arm"><inertial><mass value="1.2"/><origin xyz="0.15 0 0" rpy="0 0.3 0"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="forearm"><inertial><mass value="0.7"/><origin xyz="0.1 0.01 0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="hand"><inertial><mass value="0.3"/><origin xyz="0.03 0 0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="finger_left"><inertial><mass value="0.05"/><origin xyz="0.02 0 0"/>
    <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial></link>
  <link name="finger_right"><inertial><mass value="0.05"/><origin xyz="0.02 0 0"/>
    <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial></link>
  <link name="tcp"/>

  <joint name="finger_right_joint" type="prismatic">
    <parent link="hand"/><child link="finger_right"/>
    <origin xyz="0.06 -0.01 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.05" upper="0.05" effort="10" velocity="0.1"/>
    <mimic joint="finger_left_joint" multiplier="-1" offset="0.002"/>
  </joint>
  <joint name="lift" type="prismatic">
    <parent link="base"/><child link="column"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.4" effort="100" velocity="0.2"/>
  </joint>
  <joint name="wrist_coupled" type="revolute">
    <parent link="forearm"/><child link="hand"/>
    <origin xyz="0.25 0 0" rpy="0.2 0 -0.1"/><axis xyz="1 0 1"/>
    <limit lower="-2" upper="2" effort="5" velocity="2"/>
    <mimic joint="elbow" multiplier="-0.5" offset="0.1"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="column"/><child link="arm"/>
    <origin xyz="0.05 0 0.4" rpy="0 0.1 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="50" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="arm"/><child link="forearm"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="30" velocity="2"/>
  </joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="hand"/><child link="finger_left"/>
    <origin xyz="0.06 0.01 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
  </joint>
  <joint name="tcp_joint" type="fixed">
    <parent link="hand"/><child link="tcp"/>
    <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
</robot>
)";

TEST(JacobianTest, MimicUrdfCoupledMatchesFiniteDifferences) {
  const Model m = ParseUrdf(kMimicUrdf, "mimic_arm.urdf");
  ASSERT_EQ(m.nq(), 4);  // lift, shoulder, elbow, finger_left_joint (document order)
  EXPECT_EQ(m.coordinate(0).name, "lift");
  EXPECT_EQ(m.coordinate(1).name, "shoulder");
  EXPECT_EQ(m.coordinate(2).name, "elbow");
  EXPECT_EQ(m.coordinate(3).name, "finger_left_joint");
  test::ExpectJacobiansMatchInRandomConfigurations(m, 99u, 8);
}

TEST(JacobianTest, MimicUrdfUncoupledMatchesFiniteDifferences) {
  LoadOptions opt;
  opt.couple_mimic = false;
  const Model m = ParseUrdf(kMimicUrdf, "mimic_arm.urdf", opt);
  ASSERT_EQ(m.nq(), 6);  // every non-fixed joint in document order
  EXPECT_EQ(m.coordinate(0).name, "finger_right_joint");
  EXPECT_EQ(m.coordinate(2).name, "wrist_coupled");
  test::ExpectJacobiansMatchInRandomConfigurations(m, 100u, 8);
}

// The coupled Jacobian is the uncoupled one with each mimic column folded into its master's
// column (times the multiplier), evaluated where the mimic joint sits at multiplier·q + offset.
TEST(JacobianTest, MimicColumnsFoldIntoTheirMaster) {
  const Model coupled = ParseUrdf(kMimicUrdf, "mimic_arm.urdf");
  LoadOptions opt;
  opt.couple_mimic = false;
  const Model free = ParseUrdf(kMimicUrdf, "mimic_arm.urdf", opt);
  std::mt19937 rng(5);
  for (int k = 0; k < 5; ++k) {
    const Eigen::VectorXd q = test::RandomConfiguration(coupled, rng);
    Eigen::VectorXd qf(free.nq());
    for (int i = 0; i < coupled.nq(); ++i) qf[free.CoordinateIndex(coupled.coordinate(i).name)] = q[i];
    const double elbow = q[coupled.CoordinateIndex("elbow")];
    const double finger = q[coupled.CoordinateIndex("finger_left_joint")];
    qf[free.CoordinateIndex("wrist_coupled")] = -0.5 * elbow + 0.1;
    qf[free.CoordinateIndex("finger_right_joint")] = -1.0 * finger + 0.002;
    Data dc(coupled), df(free);
    ForwardKinematics(coupled, dc, q);
    ForwardKinematics(free, df, qf);
    for (int b = 0; b < coupled.num_bodies(); ++b) {
      const int bf = free.BodyIndex(coupled.body(b).name);
      EXPECT_TRUE(dc.X_WB[b].isApprox(df.X_WB[bf], 1e-14)) << coupled.body(b).name;
      Eigen::MatrixXd Jc(6, coupled.nq()), Jf(6, free.nq());
      BodyJacobian(coupled, dc, b, Jc);
      BodyJacobian(free, df, bf, Jf);
      Eigen::MatrixXd folded(6, coupled.nq());
      for (int i = 0; i < coupled.nq(); ++i) folded.col(i) = Jf.col(free.CoordinateIndex(coupled.coordinate(i).name));
      folded.col(coupled.CoordinateIndex("elbow")) += -0.5 * Jf.col(free.CoordinateIndex("wrist_coupled"));
      folded.col(coupled.CoordinateIndex("finger_left_joint")) +=
          -1.0 * Jf.col(free.CoordinateIndex("finger_right_joint"));
      EXPECT_LE((Jc - folded).cwiseAbs().maxCoeff(), 1e-14) << coupled.body(b).name;
    }
  }
}

TEST(JacobianTest, BundledHumanoidMatchesFiniteDifferences) {
  const Model m = LoadUrdf(DefaultRobotPath());
  ASSERT_GT(m.nq(), 0);
  test::ExpectJacobiansMatchInRandomConfigurations(m, 424242u, 6);
}

}  // namespace
}  // namespace motif
