// The controller in closed loop and its body schema: measured states slightly outside the
// limits, measured velocities, the reached predicate, re-binding of linked objects, and the
// one body-schema operation (tree, collision pairs, linked objects) on the controller's own
// Model, with clones and shared models left alone.
#include "model/body_schema.h"
#include "model/collision.h"
#include "model/error.h"
#include "model/linked_objects.h"
#include "model/tasks.h"
#include "solver/collision_cost.h"
#include "solver/controller.h"
#include "solver/secondary_cost.h"
#include "tests/solver/test_models.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

namespace motif {
namespace {

using test::PlanarArm;
using test::Translation;

std::shared_ptr<const Task> TipPosition(const Model& model) {
  return std::make_shared<PositionTask>("tip", BodyRef::Of(model.BodyIndex("effector")), BodyRef::World(),
                                        BodyRef::World(), "xy");
}

// A planar arm with two objects on the table and sphere shapes on the tip, the last link and
// the objects (for collision pairs).
Model ArmWithObjects() {
  Model m = PlanarArm(4);
  auto sphere = [&](int body, double r) {
    Geometry g;
    g.kind = Geometry::Kind::kSphere;
    g.size = Vec3(r, 0, 0);
    m.mutable_body(body).collisions.push_back(g);
  };
  const int cup = test::AddObject(m, "cup", Translation(1.2, 0.6, 0));
  const int box = test::AddObject(m, "box", Translation(0.8, -0.9, 0));
  m.mutable_body(cup).saliency = 0.9;
  m.mutable_body(box).saliency = 0.5;
  sphere(m.BodyIndex("effector"), 0.03);
  sphere(m.BodyIndex("link2"), 0.05);
  sphere(cup, 0.04);
  sphere(box, 0.04);
  return m;
}

// ---- measured state

TEST(ClosedLoop, MeasuredJointSlightlyOutsideItsLimitIsClampedAndReported) {
  const Model model = PlanarArm(4);
  Controller c(model);
  c.SetTasks({TipPosition(model)});
  c.Reset(Eigen::Vector4d(0.2, 0.3, 0.4, 0.1));
  c.SetViaPoints({c.MakeViaPoint(0.5, {{"tip", Eigen::Vector2d(1.0, 1.0)}})});
  Eigen::VectorXd q = c.q();
  q[1] = 2.8 + 1e-3;   // the servo overshot the upper limit 2.8 by 1 mrad
  q[3] = -2.8 - 2e-4;  // and another joint the lower one
  const StepReport& r = c.Step(q, Eigen::VectorXd::Zero(4), 0.01);
  EXPECT_EQ(r.clamped_joints, 2);
  EXPECT_NEAR(r.max_violation, 1e-3, 1e-12);
  EXPECT_EQ(r.worst_joint, 1);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LE(c.q()[i], 2.8);
    EXPECT_GE(c.q()[i], -2.8);
  }
  EXPECT_EQ(c.counters().steps, 1);
  EXPECT_EQ(c.counters().clamped_steps, 1);
  EXPECT_EQ(c.counters().clamped_joints, 2);
  // Inside the limits: nothing to report.
  const StepReport& ok = c.Step(c.q(), c.qdot(), 0.01);
  EXPECT_EQ(ok.clamped_joints, 0);
  EXPECT_EQ(ok.worst_joint, -1);
  EXPECT_EQ(c.counters().clamped_steps, 1);
  EXPECT_EQ(c.counters().steps, 2);
  // Beyond the tolerance, NaN, bad sizes: bad input, and the state is kept.
  const Eigen::VectorXd before = c.q();
  q = c.q();
  q[0] = 2.8 + 0.2;
  EXPECT_THROW(c.Step(q, Eigen::VectorXd(), 0.01), InputError);
  q[0] = std::nan("");
  EXPECT_THROW(c.Step(q, Eigen::VectorXd(), 0.01), InputError);
  EXPECT_THROW(c.Step(Eigen::VectorXd::Zero(3), Eigen::VectorXd(), 0.01), InputError);
  EXPECT_THROW(c.Step(c.q(), Eigen::VectorXd::Zero(3), 0.01), InputError);
  EXPECT_EQ(c.q(), before);
  // A wider tolerance accepts it; Reset clamps the same way.
  ControllerOptions wide;
  wide.limit_tolerance = 0.3;
  Controller w(model, wide);
  q = Eigen::Vector4d(3.0, 0.0, 0.0, 0.0);
  w.Reset(q);
  EXPECT_EQ(w.q()[0], 2.8);
  EXPECT_EQ(w.last_report().clamped_joints, 1);
  ControllerOptions bad;
  bad.limit_tolerance = -1.0;
  EXPECT_THROW(Controller(model, bad), InputError);
}

TEST(ClosedLoop, MeasuredVelocityStartsTheNextTaskSet) {
  // A task switch after a measured step starts the new reference with velocity J q̇_measured;
  // after an unmeasured step, with the commanded q̇.
  const Model model = PlanarArm(4);
  Controller a(model);
  a.SetTasks({TipPosition(model)});
  a.Reset(Eigen::Vector4d(0.2, 0.3, 0.4, 0.1));
  a.SetViaPoints({a.MakeViaPoint(0.5, {{"tip", Eigen::Vector2d(1.0, 1.0)}})});
  for (int k = 0; k < 10; ++k) a.Step(0.01);
  Controller b = a.Clone();
  Controller c = a.Clone();
  const Eigen::Vector4d qdot_a(0.3, -0.2, 0.1, 0.4), qdot_b(-0.5, 0.2, 0.3, 0.0);
  const Eigen::VectorXd q_meas = a.q();
  a.Step(q_meas, qdot_a, 0.01);
  b.Step(q_meas, qdot_b, 0.01);
  c.Step(q_meas, 0.01);  // no velocity measured
  EXPECT_EQ(a.q(), b.q());  // the IK step itself is position-level
  const Eigen::VectorXd qdot_cmd = c.qdot();
  for (Controller* k : {&a, &b, &c}) k->SetTasks({TipPosition(model)});
  EXPECT_LT((a.attractor().velocity() - a.jacobian() * qdot_a).norm(), 1e-12);
  EXPECT_LT((b.attractor().velocity() - b.jacobian() * qdot_b).norm(), 1e-12);
  EXPECT_LT((c.attractor().velocity() - c.jacobian() * qdot_cmd).norm(), 1e-12);
  EXPECT_GT((a.attractor().velocity() - b.attractor().velocity()).norm(), 0.1);
}

// ---- reached

TEST(ClosedLoop, ReachedSaysWhenTheFinalTargetsAreMet) {
  const Model model = PlanarArm(4);
  Controller c(model);
  c.SetTasks({TipPosition(model)});
  c.Reset(Eigen::Vector4d(0.2, 0.3, 0.4, 0.1));
  EXPECT_TRUE(c.Reached(1e-9));  // no via-points: the targets hold the current values
  c.SetViaPoints({c.MakeViaPoint(0.3, {{"tip", Eigen::Vector2d(1.2, 0.9)}}),
                  c.MakeViaPoint(0.8, {{"tip", Eigen::Vector2d(0.9, 1.1)}})});
  EXPECT_FALSE(c.Reached(1e-3));
  int first_reached = -1;
  for (int k = 0; k < 300; ++k) {
    c.Step(c.q(), 0.01);
    if (c.Reached(0.002) && first_reached < 0) first_reached = k;
    if (first_reached >= 0) {
      EXPECT_TRUE(c.Reached(0.01)) << "step " << k;  // stays reached
    }
  }
  ASSERT_GE(first_reached, 0);
  EXPECT_GE(first_reached * 0.01, 0.3);  // not before the last via-point's interval
  EXPECT_LT(c.TargetError(), 0.002);
  EXPECT_LT((c.task_values() - Eigen::Vector2d(0.9, 1.1)).norm(), 0.003);
  // New via-points: not reached any more.
  c.SetViaPoints({c.MakeViaPoint(0.5, {{"tip", Eigen::Vector2d(1.3, 0.2)}})});
  EXPECT_FALSE(c.Reached(0.01));
  EXPECT_THROW(c.Reached(-1.0), InputError);
}

// ---- re-binding

TEST(ClosedLoop, RebindingLinkedObjectsReinitialisesTheReferenceWithoutAJump) {
  // The tip follows L1 (an offset to it); when the attention switches L1 from the cup to the
  // box, the task's value jumps, its reference is re-initialised there, so the next command
  // does not jump; the task not on a linked object keeps its reference.
  Model model = ArmWithObjects();
  LinkedObjects links(1, 0.1, 0.05);
  links.Update(model);
  ASSERT_EQ(links.body(0), model.BodyIndex("cup"));
  Controller c(model);
  c.SetLinkedObjects(&links);
  auto to_l1 = std::make_shared<PositionTask>("tip_in_L1", BodyRef::Of(model.BodyIndex("effector")),
                                              BodyRef::Linked(0), BodyRef::World(), "xy");
  auto joint = std::make_shared<JointTask>("j1", std::vector<int>{0}, model);
  c.SetTasks({to_l1, joint});
  c.Reset(Eigen::Vector4d(0.2, 0.3, 0.4, 0.1));
  c.SetViaPoints({c.MakeViaPoint(1.0, {{"j1", Eigen::VectorXd::Constant(1, 0.6)}})});
  for (int k = 0; k < 20; ++k) c.Step(0.01);
  const Eigen::VectorXd r_joint = c.attractor().reference().tail(1);
  // The box becomes the most salient object.
  std::vector<double> saliency(model.num_bodies(), 0.0);
  saliency[model.BodyIndex("cup")] = 0.3;
  saliency[model.BodyIndex("box")] = 0.9;
  ASSERT_TRUE(links.Update(model, saliency));
  ASSERT_EQ(links.body(0), model.BodyIndex("box"));
  // Without re-initialising, the reference would be ~1.5 m off the task's new value.
  EXPECT_EQ(c.SetLinkedObjects(&links), 1);
  EXPECT_EQ(c.counters().rebinds, 1);
  Eigen::VectorXd x(c.task_dim());
  c.CurrentTaskValues(x);
  EXPECT_LT((c.attractor().reference().head(2) - x.head(2)).norm(), 1e-12);
  EXPECT_EQ(c.attractor().reference().tail(1), r_joint);
  c.Step(0.01);
  EXPECT_LT(c.task_error().head(2).norm(), 1e-3);  // no jump (it would be ~1.5 m)
  // Same bindings again: nothing re-initialised.
  EXPECT_EQ(c.SetLinkedObjects(&links), 0);
  // A table without the slot a task names: InputError, nothing changed.
  EXPECT_THROW(c.SetLinkedObjects(nullptr), InputError);
  EXPECT_EQ(c.linked_objects()->body(0), model.BodyIndex("box"));
}

// ---- body schema

TEST(ControllerBodySchema, AttachChangesTheControllersOwnModelInOneOperation) {
  const auto shared = std::make_shared<const Model>(ArmWithObjects());
  const Model& m = *shared;
  const int cup = m.BodyIndex("cup"), effector = m.BodyIndex("effector");
  LinkedObjects links(1, 0.1, 0.05);
  links.Update(m);
  Controller c(shared);
  EXPECT_EQ(&c.model(), shared.get());
  c.SetLinkedObjects(&links);
  auto cost = std::make_shared<CollisionCost>(CollisionModel(m), 0.1);
  c.AddSecondaryCost(cost);
  auto cup_pos = std::make_shared<PositionTask>("L1", BodyRef::Linked(0), BodyRef::World(), BodyRef::World(), "xy");
  c.SetTasks({TipPosition(m), cup_pos});
  // Put the tip on the cup first.
  c.Reset(Eigen::Vector4d(0.2, 0.3, 0.4, 0.1));
  c.SetViaPoints({c.MakeViaPoint(1.0, {{"tip", Eigen::Vector2d(1.2, 0.6)}})});
  for (int k = 0; k < 200; ++k) c.Step(0.01);
  ASSERT_TRUE(c.Reached(0.002));
  const Controller before = c.Clone();
  EXPECT_GE(cost->collision_model().FindPair(effector, cup), 0);  // tip vs cup: an environment pair

  Eigen::VectorXd x0(c.task_dim());
  c.CurrentTaskValues(x0);
  const Eigen::VectorXd r0 = c.attractor().reference();
  c.Attach(cup, effector);
  // The controller's own model changed, the shared one and the clone's did not.
  EXPECT_NE(&c.model(), shared.get());
  EXPECT_EQ(c.model().body(cup).parent, effector);
  EXPECT_EQ(shared->body(cup).parent, 0);
  EXPECT_EQ(before.model().body(cup).parent, 0);
  EXPECT_EQ(c.counters().body_schema_changes, 1);
  // Collision pairs rebuilt (the carried cup is part of the robot: no pair with the tip that
  // carries it; its own cost's pairs, not the clone's).
  EXPECT_EQ(cost->collision_model().role(cup), BodyRole::kAttached);
  EXPECT_LT(cost->collision_model().FindPair(effector, cup), 0);
  const auto* clone_cost = dynamic_cast<const CollisionCost*>(before.secondary_costs()[0].get());
  ASSERT_NE(clone_cost, nullptr);
  EXPECT_GE(clone_cost->collision_model().FindPair(effector, cup), 0);
  // Nothing jumps: task values and reference as before.
  Eigen::VectorXd x1(c.task_dim());
  c.CurrentTaskValues(x1);
  EXPECT_LT((x1 - x0).norm(), 1e-12);
  EXPECT_EQ(c.attractor().reference(), r0);
  // The cup now moves with the arm (its task has the arm's columns); move the tip alone.
  EXPECT_GT(c.jacobian().bottomRows(2).norm(), 0.1);
  c.SetTasks({TipPosition(m)});
  c.SetViaPoints({c.MakeViaPoint(1.0, {{"tip", Eigen::Vector2d(0.6, 1.2)}})});
  for (int k = 0; k < 200; ++k) c.Step(0.01);
  Eigen::VectorXd x2(c.task_dim());
  c.CurrentTaskValues(x2);
  EXPECT_LT((x2 - Eigen::Vector2d(0.6, 1.2)).norm(), 0.003);
  // The cup is carried rigidly: its offset from the tip keeps its length.
  const Vec3 offset = c.data().X_WB[cup].translation() - c.data().X_WB[effector].translation();
  EXPECT_NEAR(offset.norm(), (x0.tail(2) - x0.head(2)).norm(), 1e-9);
  // Release onto the world, by name.
  c.Detach("cup");
  EXPECT_EQ(c.model().body(cup).parent, 0);
  EXPECT_EQ(cost->collision_model().role(cup), BodyRole::kEnvironment);
  // Invalid changes: InputError, nothing changed.
  const Model* now = &c.model();
  EXPECT_THROW(c.Attach(m.BodyIndex("link2"), 0), InputError);  // hangs by a revolute joint
  EXPECT_THROW(c.Attach("cup", "no_such_body"), InputError);
  EXPECT_EQ(&c.model(), now);
}

TEST(ControllerBodySchema, AFilteredCollisionCostPairsTheNewlyCarriedObject) {
  const Model m = ArmWithObjects();
  const int cup = m.BodyIndex("cup"), box = m.BodyIndex("box"), effector = m.BodyIndex("effector");
  Controller c(m);
  PairFilter filter;
  filter.bodies = {"cup", "link2"};
  filter.others = {"box"};
  auto cost = std::make_shared<CollisionCost>(CollisionModel(m), m, filter, 0.1);
  // Before the grasp only link2–box passes (cup–box is environment vs environment).
  ASSERT_EQ(cost->pairs().size(), 1u);
  auto by_index = std::make_shared<CollisionCost>(CollisionModel(m), 0.1, 1.0, cost->pairs());
  c.AddSecondaryCost(cost);
  c.AddSecondaryCost(by_index);
  c.Reset(Eigen::Vector4d(0.2, 0.3, 0.4, 0.1));
  c.Attach(cup, effector);
  const CollisionModel& cm = cost->collision_model();
  ASSERT_EQ(cost->pairs().size(), 2u);  // link2–box and now the carried cup vs the box
  EXPECT_GE(cm.FindPair(cup, box), 0);
  // An index list keeps its body pairs (link2–box), whatever their new indices.
  ASSERT_EQ(by_index->pairs().size(), 1u);
  const CollisionPair& p = by_index->collision_model().pairs()[by_index->pairs()[0]];
  EXPECT_TRUE((p.body_a == m.BodyIndex("link2") && p.body_b == box) || (p.body_b == m.BodyIndex("link2") && p.body_a == box));
}

TEST(BodySchemaOperation, TreeCollisionPairsAndLinksChangeTogetherOrNotAtAll) {
  Model m = ArmWithObjects();
  const int cup = m.BodyIndex("cup"), effector = m.BodyIndex("effector");
  Data d(m);
  ForwardKinematics(m, d, Eigen::Vector4d(0.2, 0.3, 0.4, 0.1));
  CollisionModel cm(m);
  LinkedObjects links(2, 0.1, 0.05);
  links.Update(m);
  const Iso3 X_cup = d.X_WB[cup];
  const BodySchemaChange grasp{cup, effector};
  EXPECT_FALSE(ChangeBodySchema(m, d, std::span<const BodySchemaChange>(&grasp, 1), &cm, &links));
  EXPECT_EQ(m.body(cup).parent, effector);
  EXPECT_EQ(cm.role(cup), BodyRole::kAttached);
  EXPECT_LT((d.X_WB[cup].matrix() - X_cup.matrix()).norm(), 1e-12);  // Data refreshed, nothing moved
  // An invalid change in a list: nothing applied.
  const std::vector<BodySchemaChange> bad{{cup, 0}, {m.BodyIndex("link3"), 0}};
  EXPECT_THROW(ChangeBodySchema(m, d, bad, &cm, &links), InputError);
  EXPECT_EQ(m.body(cup).parent, effector);
  EXPECT_EQ(cm.role(cup), BodyRole::kAttached);
}

}  // namespace
}  // namespace motif
