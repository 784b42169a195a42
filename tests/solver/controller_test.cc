// Controller and rollout on arms built in code: allocation, determinism, via-points,
// task switching, limits, the recorded step, and the paper's Fig. 3.
#include "solver/controller.h"

#include "model/error.h"
#include "model/tasks.h"
#include "solver/rollout.h"
#include "solver/secondary_cost.h"
#include "tests/support/allocation_counter.h"
#include "tests/solver/test_models.h"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

namespace motif {
namespace {

using test::ExpectWithinLimits;
using test::PlanarArm;
using test::PostureCost;

std::shared_ptr<const Task> TipPosition(const Model& model, const std::string& name = "tip") {
  return std::make_shared<PositionTask>(name, BodyRef::Of(model.BodyIndex("effector")), BodyRef::World(),
                                        BodyRef::World(), "xy");
}
std::shared_ptr<const Task> TipAngle(const Model& model, const std::string& name = "tip_angle") {
  return std::make_shared<EulerTask>(name, BodyRef::Of(model.BodyIndex("effector")), BodyRef::World(), "c");
}

TEST(Controller, AllocationCounterWorks) {
  std::vector<double>* volatile v = nullptr;
  const test::Allocations a = test::CountAllocations([&] { v = new std::vector<double>(10); });
  delete v;
  EXPECT_GE(a.operator_new, 2);
  EXPECT_GE(a.malloc, 2);
  Eigen::VectorXd* volatile e = nullptr;
  const test::Allocations b = test::CountAllocations([&] { e = new Eigen::VectorXd(100); });
  delete e;
  EXPECT_GE(b.malloc, 2);  // Eigen's buffer comes from malloc, not operator new
}

TEST(Controller, NoHeapAllocationPerStep) {
  const Model model = PlanarArm(4);
  ControllerOptions opt;
  opt.ik.null_space_gain = 2.0;
  Controller c(model, opt);
  c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
  c.AddSecondaryCost(std::make_shared<PostureCost>(Eigen::VectorXd::Constant(4, 0.4)));
  c.Reset(Eigen::Vector4d(0.2, 0.3, 0.4, 0.1));
  c.SetTasks({TipPosition(model), TipAngle(model)});
  c.SetViaPoints({c.MakeViaPoint(0.5, {{"tip", Eigen::Vector2d(1.0, 1.0)}}),
                  c.MakeViaPoint(1.0, {{"tip", Eigen::Vector2d(0.5, 1.2)}, {"tip_angle", Eigen::VectorXd::Constant(1, 1.5)}})});
  c.Step(0.01);  // first step after configuration
  const test::Allocations a = test::CountAllocations([&] {
    for (int k = 0; k < 200; ++k) c.Step(0.01);
  });
  EXPECT_EQ(a.operator_new, 0);
  EXPECT_EQ(a.malloc, 0);

  // A rollout into a result of the right size does not allocate either.
  RolloutOptions ro;
  ro.steps = 150;
  RolloutResult r;
  const Eigen::VectorXd q0 = Eigen::Vector4d(0.2, 0.3, 0.4, 0.1), none;
  Rollout(c, q0, none, ro, &r);
  const test::Allocations b = test::CountAllocations([&] { Rollout(c, q0, none, ro, &r); });
  EXPECT_EQ(b.operator_new, 0);
  EXPECT_EQ(b.malloc, 0);
  ExpectWithinLimits(c.ik(), r, "allocation rollout");
}

TEST(Controller, RolloutIsDeterministic) {
  const Model model = PlanarArm(4);
  auto run = [&] {
    Controller c(model);
    c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
    c.SetTasks({TipPosition(model)});
    c.SetViaPoints({c.MakeViaPoint(0.6, {{"tip", Eigen::Vector2d(0.9, 0.9)}}),
                    c.MakeViaPoint(1.2, {{"tip", Eigen::Vector2d(-0.3, 1.4)}})});
    RolloutOptions ro;
    ro.steps = 200;
    return Rollout(c, Eigen::Vector4d(0.1, 0.2, 0.3, 0.4), ro);
  };
  const RolloutResult a = run(), b = run();
  EXPECT_EQ(a.q, b.q);  // bitwise
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.jacobian, b.jacobian);
}

TEST(Controller, ReachesViaPointsAndUnspecifiedTargetsKeepTheCurrentValue) {
  const Model model = PlanarArm(3);
  Controller c(model);
  c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
  const Eigen::Vector3d q0(0.4, 0.5, 0.6);
  c.Reset(q0);
  c.SetTasks({TipPosition(model)}, {AttractorGains{8.0, 1.0}});
  const Eigen::VectorXd x0 = c.task_values();
  // Only the x component is given: y keeps its value at the start.
  ViaPoint p;
  p.time = 1.0;
  p.target = Eigen::Vector2d(0.6, -99.0);
  p.specified = {true, false};
  c.SetViaPoints({p});
  RolloutOptions ro;
  ro.steps = 300;
  const RolloutResult r = Rollout(c, q0, ro);
  ExpectWithinLimits(c.ik(), r, "unspecified");
  EXPECT_NEAR(r.x(0, ro.steps), 0.6, 1e-6);
  EXPECT_NEAR(r.x(1, ro.steps), x0[1], 1e-6);
  for (int t = 0; t <= ro.steps; ++t) EXPECT_NEAR(r.x(1, t), x0[1], 1e-4) << "t " << t;
  // The reference starts at the current value: the first step moves the task by the
  // attractor's first increment Δt² ω² (a − x_0), not towards the target at once.
  const double first = ro.dt * ro.dt * 64.0 * std::abs(0.6 - x0[0]);
  EXPECT_LT((r.x.col(1) - r.x.col(0)).norm(), 1.01 * first);
}

TEST(Controller, SwitchingTheTaskSetDoesNotJump) {
  const Model model = PlanarArm(3);
  const double dt = 0.01;
  const Eigen::Vector2d goal(0.2, 1.2);
  for (bool keep_target : {true, false}) {
    Controller c(model);
    c.Reset(Eigen::Vector3d(0.3, 0.6, 0.5));
    c.SetTasks({TipPosition(model)});
    c.SetViaPoints({c.MakeViaPoint(1.0, {{"tip", goal}})});
    for (int k = 0; k < 40; ++k) c.Step(dt);  // mid-motion
    const Eigen::VectorXd dq_before = c.step();
    ASSERT_GT(dq_before.norm(), 1e-3);
    // New node: position and the tip angle. The new references start at the current values
    // with the current task velocity J q̇, so the joint command continues without a jump.
    c.SetTasks({TipPosition(model), TipAngle(model)});
    Eigen::VectorXd x_now(3);
    c.CurrentTaskValues(x_now);
    EXPECT_LT((c.attractor().reference() - x_now).norm(), 1e-12);
    EXPECT_LT((c.attractor().velocity() - c.jacobian() * c.qdot()).norm(), 1e-12);
    if (keep_target) c.SetViaPoints({c.MakeViaPoint(1.0, {{"tip", goal}})});  // tip_angle: unspecified
    c.Step(dt);
    const Eigen::VectorXd dq_after = c.step();
    // No jump: the step continues at the previous speed. It is not identical: the new tip-angle
    // attractor (unspecified target: hold) starts braking its rate, and the position
    // attractor brakes too when the node has no target; both change the joint velocity at a
    // rate O(ω) per second, not at once.
    EXPECT_LT((dq_after - dq_before).norm(), 0.5 * dq_before.norm()) << (keep_target ? "same target" : "hold");
    EXPECT_LT(dq_after.norm(), 1.2 * dq_before.norm());
    EXPECT_GT(dq_after.norm(), 0.8 * dq_before.norm());
    for (int k = 0; k < 300; ++k) c.Step(dt);
    EXPECT_LT(c.qdot().norm(), 0.01);
    if (keep_target) {
      EXPECT_LT((c.task_values().head<2>() - goal).norm(), 1e-5);
    }
  }
}

TEST(Controller, JointLimitsAreNeverExceededOnAnUnreachableTarget) {
  // The target is out of reach and the arm folds against its limits: saturation and velocity
  // scaling keep every step inside the box, with and without the joint-limit cost.
  const Model model = PlanarArm(4, 0.5, /*limit=*/1.2, /*velocity=*/1.5);
  for (bool limit_cost : {false, true}) {
    Controller c(model);
    if (limit_cost) c.AddSecondaryCost(std::make_shared<JointLimitCost>(model, 0.1, 1.0));
    c.SetTasks({TipPosition(model), TipAngle(model)}, {AttractorGains{10.0, 1.0}});
    c.SetViaPoints({c.MakeViaPoint(0.3, {{"tip", Eigen::Vector2d(-2.5, 0.5)}, {"tip_angle", Eigen::VectorXd::Constant(1, 3.0)}}),
                    c.MakeViaPoint(1.5, {{"tip", Eigen::Vector2d(1.0, -3.0)}})});
    RolloutOptions ro;
    ro.steps = 400;
    const RolloutResult r = Rollout(c, Eigen::Vector4d(0.5, -0.5, 0.5, -0.5), ro);
    ExpectWithinLimits(c.ik(), r, limit_cost ? "with limit cost" : "without limit cost");
    EXPECT_GT(r.saturated_steps, 0);
    EXPECT_GT(r.scaled_steps, 0);
    EXPECT_GE(r.min_limit_distance, 0.0);
    EXPECT_LE(r.max_velocity_ratio, 1.0 + 1e-9);
  }
}

TEST(Rollout, RecordReproducesEveryStep) {
  // q_{t+1} = q_t + W⁻¹_t J_tᵀ y_t − z_t + b_t and L_t L_tᵀ = J_t W⁻¹_t J_tᵀ + λI, from the
  // record alone — what an adjoint pass reads instead of recomputing the forward pass.
  const Model model = PlanarArm(4, 0.5, 1.2, 1.5);
  ControllerOptions opt;
  opt.ik.weights = Eigen::Vector4d(1.0, 2.0, 1.5, 1.0);
  Controller c(model, opt);
  c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
  c.SetTasks({TipPosition(model)});
  c.SetViaPoints({c.MakeViaPoint(0.5, {{"tip", Eigen::Vector2d(-1.5, 0.8)}}),
                  c.MakeViaPoint(1.0, {{"tip", Eigen::Vector2d(1.2, -0.9)}})});
  RolloutOptions ro;
  ro.steps = 250;
  const RolloutResult r = Rollout(c, Eigen::Vector4d(0.5, -0.5, 0.5, -0.5), ro);
  ExpectWithinLimits(c.ik(), r, "record");
  EXPECT_GT(r.saturated_steps + r.scaled_steps, 0);  // the record covers the limit cases too
  const double lambda = opt.ik.damping;
  for (int t = 0; t < ro.steps; ++t) {
    const Eigen::MatrixXd J = r.J(t);
    const Eigen::VectorXd winv = r.winv.col(t);
    const Eigen::MatrixXd L = r.L(t);
    const Eigen::MatrixXd A = J * winv.asDiagonal() * J.transpose() + lambda * Eigen::MatrixXd::Identity(2, 2);
    EXPECT_LT((L * L.transpose() - A).norm(), 1e-12 * (1.0 + A.norm())) << "t " << t;
    const Eigen::VectorXd step = winv.asDiagonal() * J.transpose() * r.y.col(t) - r.z.col(t) + r.saturated_step.col(t);
    EXPECT_LT((r.q.col(t) + step - r.q.col(t + 1)).norm(), 1e-14) << "t " << t;
    // y solves A y = s e − J b + J z.
    const Eigen::VectorXd rhs = r.scale[t] * r.error.col(t) - J * r.saturated_step.col(t) + J * r.z.col(t);
    EXPECT_LT((A * r.y.col(t) - rhs).norm(), 1e-10 * (1.0 + rhs.norm())) << "t " << t;
    // z = s α Δt W⁻¹ ∂H/∂q.
    const Eigen::VectorXd z = r.scale[t] * opt.ik.null_space_gain * ro.dt * winv.cwiseProduct(r.secondary_gradient.col(t));
    EXPECT_LT((z - r.z.col(t)).norm(), 1e-14) << "t " << t;
    for (int i = 0; i < 4; ++i) {
      if (r.saturation(i, t) != 0) {
        EXPECT_EQ(winv[i], 0.0);
      }
      if (r.saturation(i, t) == static_cast<signed char>(Saturation::kUpperPosition)) {
        EXPECT_EQ(r.q(i, t + 1), 1.2);
      }
    }
  }
}

// ---- The paper's Fig. 3: a planar redundant arm with (x, y, α) in the effector frame.

TEST(Fig3, SameEffectorFrameTaskValuesInDifferentPostures) {
  // A 4-link arm (one redundant DOF): the box's planar pose (x, y, α) in the effector's frame.
  // Three null-space preferences give three postures; all realise the same task values.
  Model model = PlanarArm(4, 0.45);
  Iso3 X_WBox = test::Translation(1.1, 0.6, 0.0);
  X_WBox.linear() = Eigen::AngleAxisd(0.5, Vec3::UnitZ()).toRotationMatrix();
  const int box = test::AddObject(model, "box", X_WBox);
  const int eff = model.BodyIndex("effector");
  const auto pos = std::make_shared<PositionTask>("box_in_effector", BodyRef::Of(box), BodyRef::Of(eff), BodyRef::Of(eff), "xy");
  const auto ang = std::make_shared<EulerTask>("box_angle_in_effector", BodyRef::Of(box), BodyRef::Of(eff), "c");
  const Eigen::Vector3d target(0.15, 0.0, 0.0);  // box 15 cm ahead of the tip, aligned with it
  std::vector<Eigen::VectorXd> postures;
  for (const Eigen::Vector4d& pref : {Eigen::Vector4d(1.0, -0.6, -0.6, 0.0), Eigen::Vector4d(0.0, 0.6, 0.6, 0.4),
                                      Eigen::Vector4d(0.5, 1.2, -1.2, 0.0)}) {
    ControllerOptions opt;
    opt.ik.null_space_gain = 3.0;
    opt.ik.damping = 1e-6;
    Controller c(model, opt);
    c.AddSecondaryCost(std::make_shared<PostureCost>(pref));
    c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
    c.SetTasks({pos, ang}, {AttractorGains{6.0, 1.0}});
    c.SetViaPoints({c.MakeViaPoint(1.0, {{"box_in_effector", target.head<2>()},
                                         {"box_angle_in_effector", target.tail<1>()}})});
    RolloutOptions ro;
    ro.steps = 800;
    const RolloutResult r = Rollout(c, Eigen::Vector4d(0.3, 0.3, 0.3, 0.3), ro);
    ExpectWithinLimits(c.ik(), r, "fig3a");
    EXPECT_LT((r.x.col(ro.steps) - target).norm(), 1e-5) << "preference " << pref.transpose();
    postures.push_back(r.q.col(ro.steps));
  }
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b)
      EXPECT_GT((postures[a] - postures[b]).norm(), 0.3) << "postures " << a << " and " << b;
}

// H = ½ (q_1 + q_2 + q_3 − φ*)²: prefers the planar tip angle φ*.
class TipAngleCost final : public SecondaryCost {
 public:
  explicit TipAngleCost(double angle) : angle_(angle) {}
  const char* name() const override { return "tip_angle"; }
  std::unique_ptr<SecondaryCost> Clone() const override { return std::make_unique<TipAngleCost>(*this); }

 protected:
  double DoEvaluate(const Model&, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) override {
    const double d = data.q.sum() - angle_;
    gradient.array() += d;
    return 0.5 * d * d;
  }

 private:
  double angle_;
};

TEST(Fig3, EffectorFrameLeavesTheRelativeOrientationFree) {
  // The paper's point: when the orientation between object and effector does not matter, the
  // task expressed in the effector's frame (the ball's position seen from the tip) is met by a
  // family of postures — its null space is the effector's pose around the ball. Expressed in
  // the ball's frame, the same postures need different values.
  Model model = PlanarArm(3, 0.5);
  const int ball = test::AddObject(model, "ball", test::Translation(1.0, 0.35, 0.0));
  const int eff = model.BodyIndex("effector");
  const auto seen_from_tip = std::make_shared<PositionTask>("ball_in_effector", BodyRef::Of(ball), BodyRef::Of(eff),
                                                            BodyRef::Of(eff), "xy");
  const PositionTask tip_in_ball("effector_in_ball", BodyRef::Of(eff), BodyRef::Of(ball), BodyRef::Of(ball), "xy");
  const Eigen::Vector2d target(0.2, 0.0);  // ball 20 cm straight ahead of the tip
  std::vector<Eigen::VectorXd> in_ball;
  std::vector<double> tip_angle;
  const std::vector<double> preferred_angles = {0.0, 0.6, 1.2};
  for (double preferred : preferred_angles) {
    ControllerOptions opt;
    opt.ik.null_space_gain = 10.0;
    opt.ik.damping = 1e-6;
    Controller c(model, opt);
    c.AddSecondaryCost(std::make_shared<TipAngleCost>(preferred));
    c.SetTasks({seen_from_tip});
    c.SetViaPoints({c.MakeViaPoint(1.0, {{"ball_in_effector", target}})});
    RolloutOptions ro;
    ro.steps = 1200;
    const RolloutResult r = Rollout(c, Eigen::Vector3d(0.2, 0.4, 0.4), ro);
    ExpectWithinLimits(c.ik(), r, "fig3b");
    EXPECT_LT((r.x.col(ro.steps) - target).norm(), 1e-6);
    Data data(model);
    ForwardKinematics(model, data, r.q.col(ro.steps));
    Eigen::VectorXd v(2);
    tip_in_ball.Value(model, data, nullptr, v);
    in_ball.push_back(v);
    tip_angle.push_back(r.q.col(ro.steps).sum());
    EXPECT_NEAR(tip_angle.back(), preferred, 0.02);  // the null space realised the preference
  }
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) {
      EXPECT_GT(std::abs(tip_angle[a] - tip_angle[b]), 0.5) << a << " vs " << b;
      EXPECT_GT((in_ball[a] - in_ball[b]).norm(), 0.1) << a << " vs " << b;
    }
}

TEST(Controller, BadInputThrows) {
  const Model model = PlanarArm(3, 0.5, 1.0);
  Controller c(model);
  EXPECT_THROW(c.Reset(Eigen::Vector2d::Zero()), InputError);
  EXPECT_THROW(c.Reset(Eigen::Vector3d(1.5, 0.0, 0.0)), InputError);
  EXPECT_THROW(c.Reset(Eigen::Vector3d(NAN, 0.0, 0.0)), InputError);
  EXPECT_THROW(c.SetTasks({TipPosition(model), TipPosition(model)}), InputError);  // duplicate names
  EXPECT_THROW(c.SetTasks({nullptr}), InputError);
  EXPECT_THROW(c.SetTasks({TipPosition(model)}, {AttractorGains{0.0, 1.0}}), InputError);
  c.SetTasks({TipPosition(model)});
  EXPECT_THROW(c.MakeViaPoint(1.0, {{"nope", Eigen::Vector2d::Zero()}}), InputError);
  EXPECT_THROW(c.MakeViaPoint(1.0, {{"tip", Eigen::Vector3d::Zero()}}), InputError);
  EXPECT_THROW(c.Step(0.0), InputError);
  ControllerOptions bad;
  bad.feedback_gain = 1.5;
  EXPECT_THROW(Controller(model, bad), InputError);
  RolloutOptions ro;
  ro.steps = -1;
  EXPECT_THROW(Rollout(c, Eigen::Vector3d::Zero(), ro), InputError);
}

}  // namespace
}  // namespace motif
