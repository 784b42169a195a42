// Invariance (issue 10): one stack primitive, learnt once from left-hand demonstrations with
// L2's axial task frame, reproduced with L2 turned about its axis, in mirrored scenes with the
// right hand; every result "usable" (converged after the re-check). The bimanual case does not
// hold yet (the right hand pushes L2 into the table): see the report of issue 10.
#include "model/scene.h"
#include "solver/learning/primitive.h"
#include "solver/movement/movement.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace motif::movement {
namespace {

std::string Source(const std::string& rel) { return std::string(MOTIF_SOURCE_DIR) + "/" + rel; }

std::shared_ptr<const Robot> Humanoid() {
  static const auto robot = LoadRobot(DefaultRobotDescriptionPath());
  return robot;
}

MovementSpec Spec(Scene scene, const std::string& hand = "left") {
  MovementSpec s;
  s.name = scene.name;
  s.robot = Humanoid();
  s.scene = std::move(scene);
  s.primitive = learning::LoadPrimitive(Source("service/requests/stack.primitive.json"));
  s.hand = hand;
  s.solver.name = "lbfgs";
  s.solver.max_iterations = 100;
  s.solver.tolerance = 1e-6;
  s.solver.record_history = false;
  return s;
}

Scene LoadNamed(const std::string& name) { return LoadScene(Source("model/assets/scenes/" + name + ".json")); }

// The scene reflected in the robot's sagittal plane (y → −y): X ↦ M X M, M = diag(1, −1, 1).
Scene Mirrored(Scene s) {
  Eigen::Matrix3d M = Eigen::Vector3d(1, -1, 1).asDiagonal();
  auto mirror = [&](Iso3& X) {
    X.linear() = M * X.linear() * M;
    X.translation() = M * X.translation();
  };
  for (SceneObject& o : s.objects) {
    mirror(o.X_PO);
    for (Geometry& g : o.shapes) mirror(g.X_BG);
    if (o.X_OGrasp) mirror(*o.X_OGrasp);
  }
  s.name += "_mirrored";
  return s;
}

double Term(const MovementResult& r, const std::string& name) {
  for (const auto& [n, v] : r.cost)
    if (n == name) return v;
  return NAN;
}

void ExpectUsable(const MovementResult& r) {
  EXPECT_EQ(r.status, MovementStatus::kConverged) << r.name << ": " << MovementStatusName(r.status) << ": " << r.message;
  EXPECT_TRUE(r.worst.checked);
  EXPECT_GE(r.worst.distance, r.worst.required) << r.worst.body_a << "-" << r.worst.body_b << " at " << r.worst.time;
  EXPECT_GE(r.joint_limit_margin, 0.0);
}

TEST(Invariance, PrimitiveUsesTheAxialFrameOfTheCup) {
  const learning::Primitive p = learning::LoadPrimitive(Source("service/requests/stack.primitive.json"));
  EXPECT_EQ(p.task.l2_symmetry, learning::Symmetry::kAxial);
  // L1 starts on the frame's +x side, at the heading's zero.
  EXPECT_GT(p.mean(0, 0), 0.1);
  EXPECT_NEAR(p.mean(0, 1), 0.0, 0.02);
}

TEST(Invariance, TurningTheCupAboutItsAxisChangesNothing) {
  double reference = 0.0;
  for (int quarter = 0; quarter < 4; ++quarter) {
    Scene scene = LoadNamed("stack_obstacle");
    for (SceneObject& o : scene.objects)
      if (o.name == "cup_blue")
        o.X_PO.linear() = Eigen::AngleAxisd(quarter * std::numbers::pi / 2, Vec3::UnitZ()).toRotationMatrix() * o.X_PO.linear();
    scene.name += "_turned_" + std::to_string(90 * quarter);
    Movement m(Spec(scene));
    const MovementResult r = m.Solve();
    ExpectUsable(r);
    const double imitation = Term(r, "imitation");
    if (quarter == 0) reference = imitation;
    EXPECT_NEAR(imitation, reference, 1e-6 * reference) << scene.name;
  }
}

TEST(Invariance, MirroredScenesWithTheRightHand) {
  for (const char* name : {"stack_left", "stack_obstacle"}) {
    Movement left(Spec(LoadNamed(name), "left"));
    const MovementResult l = left.Solve();
    ExpectUsable(l);
    Movement right(Spec(Mirrored(LoadNamed(name)), "right"));
    EXPECT_EQ(right.model().body(right.hand()).name, "right_grasp");
    const MovementResult r = right.Solve();
    ExpectUsable(r);
    EXPECT_LE(Term(r, "imitation"), 1.5 * Term(l, "imitation")) << name;
  }
}

}  // namespace
}  // namespace motif::movement
