// Body schema (attach/detach) and linked objects (attention, threshold, hysteresis).
#include "model/body_schema.h"
#include "model/error.h"
#include "model/kinematics.h"
#include "model/linked_objects.h"
#include "model/tasks.h"

#include <gtest/gtest.h>

#include <random>

namespace motif {
namespace {

// world → shoulder (revolute z) → arm (revolute y) → hand (fixed), twice; table objects.
Model ArmsAndObjects() {
  Model m;
  m.set_name("arms");
  auto joint = [&](const std::string& name, const std::string& parent, JointType type, Vec3 xyz, Vec3 axis) {
    Body b;
    b.name = name;
    b.parent = m.BodyIndex(parent);
    b.joint.name = name + "_joint";
    b.joint.type = type;
    b.joint.X_PJ.translation() = xyz;
    b.joint.axis = axis;
    b.joint.lower = -3;
    b.joint.upper = 3;
    return m.AddBody(b);
  };
  for (const std::string side : {"left", "right"}) {
    const double s = side == "left" ? 1 : -1;
    joint(side + "_shoulder", "world", JointType::kRevolute, Vec3(0, s * 0.2, 1.0), Vec3::UnitZ());
    joint(side + "_arm", side + "_shoulder", JointType::kRevolute, Vec3(0, 0, 0), Vec3::UnitY());
    joint(side + "_hand", side + "_arm", JointType::kFixed, Vec3(0.5, 0, 0), Vec3::UnitZ());
  }
  auto object = [&](const std::string& name, const std::string& parent, Vec3 xyz, double saliency) {
    Body b;
    b.name = name;
    b.parent = m.BodyIndex(parent);
    b.is_object = true;
    b.saliency = saliency;
    b.joint.name = name + "_fix";
    b.joint.X_PJ.translation() = xyz;
    return m.AddBody(b);
  };
  object("cup", "world", Vec3(0.5, 0.2, 1.0), 0.9);
  object("box", "world", Vec3(0.5, -0.2, 1.0), 0.6);
  object("tray", "world", Vec3(0.7, 0.0, 0.8), 0.3);
  object("tray_cup_a", "tray", Vec3(0.05, 0.05, 0.02), 0.0);
  object("tray_cup_b", "tray", Vec3(-0.05, -0.05, 0.02), 0.0);
  return m;
}

int LeftArmColumns(const Model& m, const Eigen::MatrixXd& J) {
  return (J.col(m.CoordinateIndex("left_shoulder_joint")).norm() > 1e-9) +
         (J.col(m.CoordinateIndex("left_arm_joint")).norm() > 1e-9);
}
int RightArmColumns(const Model& m, const Eigen::MatrixXd& J) {
  return (J.col(m.CoordinateIndex("right_shoulder_joint")).norm() > 1e-9) +
         (J.col(m.CoordinateIndex("right_arm_joint")).norm() > 1e-9);
}

TEST(BodySchema, AttachedObjectMovesWithTheArmAndGetsItsColumns) {
  Model m = ArmsAndObjects();
  Data d(m);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.nq());
  ForwardKinematics(m, d, q);
  const int cup = m.BodyIndex("cup");
  const Iso3 before = d.X_WB[cup];
  Attach(m, d, "cup", "left_hand");
  ForwardKinematics(m, d, q);
  EXPECT_TRUE(d.X_WB[cup].isApprox(before, 1e-12)) << "attaching must not move the object";

  PositionTask t("cup", BodyRef::Of(cup), BodyRef::World(), BodyRef::World());
  Eigen::VectorXd x(3);
  Eigen::MatrixXd J(3, m.nq());
  t.Compute(m, d, nullptr, x, J);
  EXPECT_EQ(LeftArmColumns(m, J), 2);
  EXPECT_EQ(RightArmColumns(m, J), 0);

  q[m.CoordinateIndex("left_shoulder_joint")] = 0.4;
  ForwardKinematics(m, d, q);
  const Iso3 X_HC_expected = d.X_WB[m.BodyIndex("left_hand")].inverse() * d.X_WB[cup];
  EXPECT_FALSE(d.X_WB[cup].isApprox(before, 1e-6)) << "moving the arm must move the object";
  // the relative pose hand → cup is the one at grasp time
  Data d0(m);
  ForwardKinematics(m, d0, Eigen::VectorXd::Zero(m.nq()));
  EXPECT_TRUE(X_HC_expected.isApprox(d0.X_WB[m.BodyIndex("left_hand")].inverse() * d0.X_WB[cup], 1e-12));

  // Put it down somewhere else and detach: it stays where it was put.
  const Iso3 put = d.X_WB[cup];
  Detach(m, d, "cup");
  q.setZero();
  ForwardKinematics(m, d, q);
  EXPECT_TRUE(d.X_WB[cup].isApprox(put, 1e-12));
  t.Compute(m, d, nullptr, x, J);
  EXPECT_EQ(J.norm(), 0.0);
}

TEST(BodySchema, BimanualRelativeTaskHasBothArmsColumns) {
  Model m = ArmsAndObjects();
  Data d(m);
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  Attach(m, d, "cup", "left_hand");
  Attach(m, d, "box", "right_hand");
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  PositionTask t("cup_in_box", BodyRef::Of(m.BodyIndex("cup")), BodyRef::Of(m.BodyIndex("box")),
                 BodyRef::Of(m.BodyIndex("box")));
  Eigen::VectorXd x(3);
  Eigen::MatrixXd J(3, m.nq());
  t.Compute(m, d, nullptr, x, J);
  EXPECT_EQ(LeftArmColumns(m, J), 2);
  EXPECT_EQ(RightArmColumns(m, J), 2);
}

TEST(BodySchema, BothHandsOnOneObjectHoldTask) {
  // Fig. 6c: the cup hangs from the right hand; the left hand's grasp is a task on the cup.
  Model m = ArmsAndObjects();
  Data d(m);
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  Attach(m, d, "cup", "right_hand");
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  std::vector<Eigen::VectorXd> targets;
  auto tasks = HoldGraspTasks(m, d, m.BodyIndex("left_hand"), m.BodyIndex("cup"), &targets);
  ASSERT_EQ(tasks.size(), 2u);
  Eigen::VectorXd x(3);
  Eigen::MatrixXd J(3, m.nq());
  tasks[0]->Compute(m, d, nullptr, x, J);
  EXPECT_LT((x - targets[0]).norm(), 1e-12);
  EXPECT_EQ(LeftArmColumns(m, J), 2);
  EXPECT_EQ(RightArmColumns(m, J), 2);
}

TEST(BodySchema, TrayCarriesItsCups) {
  Model m = ArmsAndObjects();
  Data d(m);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.nq());
  ForwardKinematics(m, d, q);
  const int a = m.BodyIndex("tray_cup_a");
  const Iso3 X_TA = d.X_WB[m.BodyIndex("tray")].inverse() * d.X_WB[a];
  Attach(m, d, "tray", "right_hand");
  q[m.CoordinateIndex("right_shoulder_joint")] = -0.7;
  q[m.CoordinateIndex("right_arm_joint")] = 0.3;
  ForwardKinematics(m, d, q);
  EXPECT_TRUE((d.X_WB[m.BodyIndex("tray")].inverse() * d.X_WB[a]).isApprox(X_TA, 1e-12));
  EXPECT_TRUE(m.IsAncestor(m.BodyIndex("right_hand"), a));
  // The cup on the tray now has the right arm's columns.
  PositionTask t("a", BodyRef::Of(a), BodyRef::World(), BodyRef::World());
  Eigen::VectorXd x(3);
  Eigen::MatrixXd J(3, m.nq());
  t.Compute(m, d, nullptr, x, J);
  EXPECT_EQ(RightArmColumns(m, J), 2);
}

TEST(BodySchema, RejectsCyclesAndMovingJoints) {
  Model m = ArmsAndObjects();
  Data d(m);
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  EXPECT_THROW(Attach(m, d, "tray", "tray_cup_a"), InputError);         // into its own subtree
  EXPECT_THROW(Attach(m, d, "left_arm", "right_hand"), InputError);     // hangs by a revolute joint
  EXPECT_THROW(Attach(m, d, "no_such", "right_hand"), InputError);
  EXPECT_THROW(Attach(m, d, m.BodyIndex("cup"), 999), InputError);
}

TEST(LinkedObjects, BindsBySaliencyAndRebindsTasksWhenTheOrderChanges) {
  Model m = ArmsAndObjects();
  Data d(m);
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  LinkedObjects links(2, 0.1, 0.05);
  EXPECT_TRUE(links.Update(m));
  EXPECT_EQ(links.body(0), m.BodyIndex("cup"));
  EXPECT_EQ(links.body(1), m.BodyIndex("box"));

  PositionTask t("L1", BodyRef::Linked(0), BodyRef::World(), BodyRef::World());
  Eigen::VectorXd x(3);
  Eigen::MatrixXd J(3, m.nq());
  t.Compute(m, d, &links, x, J);
  EXPECT_NEAR(x.y(), 0.2, 1e-12);  // the cup

  m.mutable_body(m.BodyIndex("box")).saliency = 0.97;  // the tutor points at the box (0.07 > h above the cup)
  EXPECT_TRUE(links.Update(m));
  EXPECT_EQ(links.body(0), m.BodyIndex("box"));
  EXPECT_EQ(links.body(1), m.BodyIndex("cup"));
  t.Compute(m, d, &links, x, J);
  EXPECT_NEAR(x.y(), -0.2, 1e-12);  // the same task now acts on the box
}

TEST(LinkedObjects, NoRebindingUnderNoiseWithinHysteresis) {
  Model m = ArmsAndObjects();
  LinkedObjects links(2, 0.1, 0.05);
  std::vector<double> s(m.num_bodies(), 0.0);
  const int cup = m.BodyIndex("cup"), box = m.BodyIndex("box");
  s[cup] = 0.70;
  s[box] = 0.68;
  links.Update(m, s);
  ASSERT_EQ(links.body(0), cup);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(-0.02, 0.02);
  int changes = 0;
  for (int k = 0; k < 1000; ++k) {
    std::vector<double> n = s;
    n[cup] += noise(rng);
    n[box] += noise(rng);
    changes += links.Update(m, n);
  }
  EXPECT_EQ(changes, 0);
  EXPECT_EQ(links.body(0), cup);
  // A clear overtaking (more than the hysteresis) does re-bind.
  s[box] = 0.80;
  EXPECT_TRUE(links.Update(m, s));
  EXPECT_EQ(links.body(0), box);
}

TEST(LinkedObjects, FallsBackToTheWorldBelowThreshold) {
  Model m = ArmsAndObjects();
  LinkedObjects links(3, 0.5, 0.05);
  links.Update(m);  // saliencies 0.9, 0.6, 0.3: only two pass 0.5 + h
  EXPECT_EQ(links.body(0), m.BodyIndex("cup"));
  EXPECT_EQ(links.body(1), m.BodyIndex("box"));
  EXPECT_EQ(links.body(2), 0);
  m.mutable_body(m.BodyIndex("box")).saliency = 0.47;  // within hysteresis below: still bound
  links.Update(m);
  EXPECT_EQ(links.body(1), m.BodyIndex("box"));
  m.mutable_body(m.BodyIndex("box")).saliency = 0.40;  // clearly below: world
  EXPECT_TRUE(links.Update(m));
  EXPECT_EQ(links.body(1), 0);
  Data d(m);
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  PositionTask t("L2", BodyRef::Linked(1), BodyRef::World(), BodyRef::World());
  Eigen::VectorXd x(3);
  Eigen::MatrixXd J(3, m.nq());
  t.Compute(m, d, &links, x, J);
  EXPECT_EQ(x.norm(), 0.0);  // the world origin
  EXPECT_THROW(links.body(3), InputError);
}

}  // namespace
}  // namespace motif
