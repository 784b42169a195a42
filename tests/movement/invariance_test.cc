// Invariance (issue 10): one stack primitive, learnt once from left-hand demonstrations with
// L2's axial task frame, reproduced with L2 turned about its axis, in mirrored scenes with the
// right hand, and bimanually (L2 in the right hand, held upright and lifted off the table by the
// movement's "l2_height" task); every result "usable" (converged after the re-check, which also
// checks L2 against the table and each carried cup against the other hand).
#include "model/scene.h"
#include "service/movement_request.h"
#include "solver/learning/primitive.h"
#include "solver/movement/movement.h"

#include <gtest/gtest.h>

#include <algorithm>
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

TEST(Invariance, BothHandsKeepL2AboveTheTable) {
  // The shipped request as `motif solve` runs it (Ipopt).
  const MovementRequest request = LoadRequest(Source("service/requests/bimanual_stack.json"));
  Movement m(ToSpec(request));
  const MovementResult r = m.Solve();
  ExpectUsable(r);
  const auto& tasks = m.problem().setup().controller->tasks();
  EXPECT_TRUE(std::any_of(tasks.begin(), tasks.end(), [](const auto& t) { return t->name() == "l2_height"; }));
  // L1 ends on L2 (the final task value at the primitive's last mean).
  const int T = static_cast<int>(r.x.cols()) - 1;
  EXPECT_LT((r.x.col(T) - r.mean.col(T)).norm(), 0.01) << r.x.col(T).transpose();
}

TEST(Invariance, EachCarriedCupIsCheckedAgainstTheOtherHand) {
  // The red cup (L1, left hand) 1.5 cm beside the blue one (L2, right hand): at the start the
  // hands' fingers are between the cups, closer than the clearance to the other hand's cup. Not
  // an intended contact (those are with objects only), so the re-check names that pair.
  Scene scene = LoadScene(Source("model/assets/scenes/bimanual_stack.json"));
  Vec3 blue = Vec3::Zero();
  for (const SceneObject& o : scene.objects)
    if (o.name == "cup_blue") blue = o.X_PO.translation();
  for (SceneObject& o : scene.objects)
    if (o.name == "cup_red") o.X_PO.translation() = blue + Vec3(0.0, 0.085, 0.0);
  MovementSpec s = Spec(scene);
  s.attach = {{"cup_blue", "right"}};
  Movement m(s);
  const ClearanceFinding f = m.CheckClearance(m.q_start());
  ASSERT_TRUE(f.checked);
  EXPECT_LT(f.distance, f.required) << f.body_a << "–" << f.body_b;
  EXPECT_FALSE(f.contact);
  const bool red_by_right = (f.body_a == "cup_red" || f.body_b == "cup_red") &&
                            (f.body_a.rfind("right_", 0) == 0 || f.body_b.rfind("right_", 0) == 0);
  const bool blue_by_left = (f.body_a == "cup_blue" || f.body_b == "cup_blue") &&
                            (f.body_a.rfind("left_", 0) == 0 || f.body_b.rfind("left_", 0) == 0);
  EXPECT_TRUE(red_by_right || blue_by_left) << f.body_a << "–" << f.body_b << ": " << f.distance;
}

}  // namespace
}  // namespace motif::movement
