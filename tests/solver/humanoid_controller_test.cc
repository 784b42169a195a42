// The controller on the bundled humanoid: reaching random reachable targets, collision
// avoidance in the null space, relative and coordinated bimanual tasks, and no allocation
// per step with the full task set (both hands, gaze, collision pairs).
#include "model/body_schema.h"
#include "model/collision.h"
#include "model/error.h"
#include "model/linked_objects.h"
#include "model/scene.h"
#include "model/tasks.h"
#include "solver/collision_cost.h"
#include "solver/controller.h"
#include "solver/rollout.h"
#include "solver/secondary_cost.h"
#include "tests/support/allocation_counter.h"
#include "tests/solver/test_models.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <random>
#include <span>
#include <thread>
#include <vector>

namespace motif {
namespace {

using test::ExpectWithinLimits;

constexpr double kDeg = M_PI / 180.0;

void SetJoint(const Model& model, Eigen::VectorXd& q, const std::string& name, double value) {
  q[model.CoordinateIndex(name)] = value;
}

// Both arms forward in front of the chest, elbows bent.
Eigen::VectorXd ArmsForward(const Model& model) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
  for (const char* side : {"left", "right"}) {
    const std::string s(side);
    SetJoint(model, q, s + "_shoulder_pitch", -0.9);
    SetJoint(model, q, s + "_elbow", -0.9);
  }
  return q;
}

// Pose error: position difference and rotation angle between two frames.
std::pair<double, double> PoseError(const Iso3& a, const Iso3& b) {
  return {(a.translation() - b.translation()).norm(), test::RotationAngle(a.linear(), b.linear())};
}

// ---- Reaching: 200 seeded random targets, reachable by construction.

struct ReachStats {
  int trials = 0, reached = 0, colliding_goals = 0;
  double median_time = 0.0, max_time = 0.0;
};

// Targets: the grasp frame (right and left hand alternately) at a random configuration drawn
// uniformly within the joint limits; with randomise_base false the base joints of the random
// configuration stay at the start (the base still moves during the reach). Start: the middle
// of every joint range. One via-point: the attractor runs straight to the target in the
// target's frame (position and Euler angles).
// Success: within 1 mm and 0.5° at the end of the movement time.
ReachStats Reach(bool randomise_base, int trials, double movement_time, std::uint32_t seed) {
  Model model = LoadUrdf(DefaultRobotPath());
  const int target = test::AddObject(model, "reach_target", Iso3::Identity());
  Data data(model);
  const CollisionModel cmodel(model);
  CollisionData cdata(cmodel);
  // Start in the middle of every joint range (the base at 0), as far from the limits as it gets.
  const Eigen::VectorXd q_start = NeutralConfiguration(model);
  const int base[3] = {model.CoordinateIndex("base_x"), model.CoordinateIndex("base_y"),
                       model.CoordinateIndex("base_yaw")};
  std::mt19937 rng(seed);
  RolloutOptions ro;
  ro.dt = 0.01;
  ro.steps = static_cast<int>(std::lround(movement_time / ro.dt));
  ro.record = false;
  RolloutResult r;
  ReachStats stats;
  std::vector<double> times;
  for (int trial = 0; trial < trials; ++trial) {
    const std::string side = trial % 2 == 0 ? "right" : "left";
    const int grasp = model.BodyIndex(side + "_grasp");
    Eigen::VectorXd q_goal = test::RandomConfiguration(model, rng);
    if (!randomise_base)
      for (int i : base) q_goal[i] = q_start[i];
    ForwardKinematics(model, data, q_goal);
    const double self_d = MinimumDistance(cmodel, data, cdata);
    const Iso3 X_goal = data.X_WB[grasp];
    model.Reparent(target, 0, X_goal);  // the target frame is a scene body placed at the goal
    // One controller per trial (a controller's model changes through the controller).
    Controller c(model);
    c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
    // Grasp frame in the target's frame: position and Euler angles, both driven to 0.
    auto pos = std::make_shared<PositionTask>("grasp_position", BodyRef::Of(grasp), BodyRef::Of(target),
                                              BodyRef::Of(target));
    auto rot = std::make_shared<EulerTask>("grasp_orientation", BodyRef::Of(grasp), BodyRef::Of(target));
    c.Reset(q_start);
    c.SetTasks({pos, rot}, {AttractorGains{4.0, 1.0}});
    c.SetViaPoints({c.MakeViaPoint(1.0, {{"grasp_position", Eigen::Vector3d::Zero()},
                                         {"grasp_orientation", Eigen::Vector3d::Zero()}})});
    Rollout(c, q_start, Eigen::VectorXd(), ro, &r);
    ExpectWithinLimits(c.ik(), r, "reaching trial " + std::to_string(trial));
    ForwardKinematics(model, data, r.q.col(ro.steps));
    const auto [ep, er] = PoseError(data.X_WB[grasp], X_goal);
    ++stats.trials;
    if (self_d < 0.0) ++stats.colliding_goals;
    if (ep < 1e-3 && er < 0.5 * kDeg) {
      ++stats.reached;
      int t_in = ro.steps;  // first time from which the pose stays within tolerance
      for (int t = ro.steps; t >= 0; --t) {
        ForwardKinematics(model, data, r.q.col(t));
        const auto [p, a] = PoseError(data.X_WB[grasp], X_goal);
        if (p >= 1e-3 || a >= 0.5 * kDeg) break;
        t_in = t;
      }
      times.push_back(t_in * ro.dt);
    } else {
      std::printf("reaching%s: miss trial %d (%s hand): %.1f mm, %.2f deg; goal base (%.2f, %.2f, %.2f), final base "
                  "(%.2f, %.2f, %.2f)\n",
                  randomise_base ? " (whole body)" : "", trial, side.c_str(), 1e3 * ep, er / kDeg, q_goal[base[0]],
                  q_goal[base[1]], q_goal[base[2]], r.q(base[0], ro.steps), r.q(base[1], ro.steps),
                  r.q(base[2], ro.steps));
      for (int i = 0; i < model.nq(); ++i) {
        const double lo = c.ik().lower()[i], hi = c.ik().upper()[i], v = r.q(i, ro.steps);
        if (v - lo < 1e-3 * (hi - lo) || hi - v < 1e-3 * (hi - lo))
          std::printf("    at its limit: %s = %.3f\n", model.coordinate(i).name.c_str(), v);
      }
    }
  }
  std::sort(times.begin(), times.end());
  if (!times.empty()) stats.median_time = times[times.size() / 2], stats.max_time = times.back();
  std::printf("reaching%s: %d / %d targets (%.1f %%) within 1 mm and 0.5 deg at t = %.1f s; time to tolerance "
              "median %.2f s, max %.2f s\n",
              randomise_base ? " (whole body)" : "", stats.reached, stats.trials, 100.0 * stats.reached / stats.trials,
              movement_time, stats.median_time, stats.max_time);
  std::printf("reaching%s: %d of the goal configurations are in self-collision (kept: kinematically reachable)\n",
              randomise_base ? " (whole body)" : "", stats.colliding_goals);
  return stats;
}

TEST(HumanoidReaching, RandomReachableTargets) {
  // Upper body (torso, head, both arms, grippers) random within limits; base at the start.
  // Measured when this was written: 199 / 200 with this seed; 1981 / 2000 (99.05 %) over seeds
  // 11-20, 195 to 200 per seed: a local controller without planning sits right at 99 %.
  const ReachStats s = Reach(false, 200, 5.0, 20100918);
  RecordProperty("reach_rate", std::to_string(static_cast<double>(s.reached) / s.trials));
  EXPECT_GE(s.reached, 198);  // >= 99 %
}

TEST(HumanoidReaching, RandomReachableTargetsWholeBody) {
  // The base's x, y (±2 m) and yaw (±π) random too: the hand target can be 2.8 m away and behind
  // the robot. A local controller (no planning) gets stuck on some of these — the base runs into
  // its ±2 m limit or turns the wrong way — so this only guards against regressions
  // (197 / 200 with this seed when this was written; 1956 / 2000 over seeds 11-20, 190 to 198).
  const ReachStats s = Reach(true, 200, 8.0, 20100918);
  RecordProperty("reach_rate_whole_body", std::to_string(static_cast<double>(s.reached) / s.trials));
  EXPECT_GE(s.reached, 190);
}

// ---- Collision avoidance in the null space.

TEST(HumanoidCollision, NullSpaceAvoidanceKeepsTheArmClearOfASphere) {
  // The right hand moves on a position-only task (3 of 23 DOF). A sphere is put where the
  // free movement would sweep the right elbow through it, away from the hand's own path. The
  // proximity cost acts from kInfluence on; the test demands the clearance kClearance.
  constexpr double kRadius = 0.06, kInfluence = 0.12, kClearance = 0.05;
  Model model = LoadUrdf(DefaultRobotPath());
  Body sphere;
  sphere.name = "obstacle_sphere";
  sphere.parent = 0;
  sphere.joint.name = "obstacle_sphere_joint";
  sphere.joint.type = JointType::kFixed;
  sphere.joint.X_PJ = test::Translation(5.0, 5.0, 5.0);  // out of the way for the first run
  sphere.is_object = true;
  Geometry g;
  g.kind = Geometry::Kind::kSphere;
  g.size = Vec3(kRadius, 0, 0);
  sphere.collisions.push_back(g);
  const int obstacle = model.AddBody(sphere);
  const CollisionModel cmodel(model);
  PairFilter filter;
  filter.bodies = {"obstacle_sphere"};
  const std::vector<int> pairs = cmodel.SelectPairs(model, filter);
  ASSERT_GT(pairs.size(), 5u);

  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(model.nq());
  SetJoint(model, q0, "right_shoulder_pitch", -0.3);
  SetJoint(model, q0, "right_elbow", -1.4);
  const Eigen::Vector3d goal_offset(0.25, -0.2, 0.25);  // forward, outwards and up
  const int grasp = model.BodyIndex("right_grasp");
  const int elbow = model.BodyIndex("right_forearm");
  auto hand = std::make_shared<PositionTask>("hand", BodyRef::Of(grasp), BodyRef::World(), BodyRef::World());
  RolloutOptions ro;
  ro.steps = 400;

  auto run = [&](bool avoid, RolloutResult* r) {
    ControllerOptions opt;
    opt.ik.null_space_gain = 1.0;
    Controller c(model, opt);
    c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
    if (avoid) c.AddSecondaryCost(std::make_shared<CollisionCost>(cmodel, kInfluence, 1.0, pairs));
    c.Reset(q0);
    c.SetTasks({hand}, {AttractorGains{3.0, 1.0}});
    c.SetViaPoints({c.MakeViaPoint(1.0, {{"hand", Eigen::Vector3d(c.task_values() + goal_offset)}})});
    Rollout(c, q0, Eigen::VectorXd(), ro, r);
    ExpectWithinLimits(c.ik(), *r, avoid ? "with avoidance" : "without avoidance");
  };
  auto clearance = [&](const RolloutResult& r) {
    Data data(model);
    CollisionData cdata(cmodel);
    double d = std::numeric_limits<double>::infinity();
    for (int t = 0; t <= r.steps; ++t) {
      ForwardKinematics(model, data, r.q.col(t));
      d = std::min(d, MinimumDistance(cmodel, data, cdata, std::span<const int>(pairs)));
    }
    return d;
  };

  // 1. Free run. Candidate spheres: at the elbow while the arm moves, pushed 2 cm away from
  // the hand's path. Keep those that the free run hits, that leave the arm clear at the start
  // (beyond the cost's reach) and the hand clear all along; take the one farthest from the
  // hand's path.
  RolloutResult free_run;
  run(false, &free_run);
  Data data(model);
  CollisionData cdata(cmodel);
  std::vector<int> hand_pairs;
  for (int p : pairs) {
    const std::string& a = model.body(cmodel.pairs()[p].body_a).name;
    if (a == "right_hand" || a == "right_finger_a" || a == "right_finger_b") hand_pairs.push_back(p);
  }
  ASSERT_FALSE(hand_pairs.empty());
  auto min_over_run = [&](const RolloutResult& r, const std::vector<int>& sel) {
    double d = std::numeric_limits<double>::infinity();
    for (int t = 0; t <= r.steps; ++t) {
      ForwardKinematics(model, data, r.q.col(t));
      d = std::min(d, MinimumDistance(cmodel, data, cdata, std::span<const int>(sel)));
    }
    return d;
  };
  double best = -1.0;
  Vec3 centre = Vec3::Zero();
  for (int t = 15; t <= 120; t += 3) {
    ForwardKinematics(model, data, free_run.q.col(t));
    const Vec3 p = data.X_WB[elbow].translation();
    double d_path = std::numeric_limits<double>::infinity();
    Vec3 nearest = Vec3::Zero();
    for (int s = 0; s <= ro.steps; ++s) {
      const double d = (free_run.x.col(s) - p).norm();
      if (d < d_path) d_path = d, nearest = free_run.x.col(s);
    }
    if (d_path <= best) continue;
    const Vec3 c = p + 0.02 * (p - nearest).normalized();
    model.Reparent(obstacle, 0, test::Translation(c.x(), c.y(), c.z()));
    ForwardKinematics(model, data, q0);
    if (MinimumDistance(cmodel, data, cdata, std::span<const int>(pairs)) < kInfluence + 0.02) continue;
    if (min_over_run(free_run, hand_pairs) < 2.0 * kClearance) continue;
    if (min_over_run(free_run, pairs) > 0.0) continue;
    best = d_path;
    centre = c;
  }
  ASSERT_GT(best, 0.0) << "no sphere placement fits this movement";
  model.Reparent(obstacle, 0, test::Translation(centre.x(), centre.y(), centre.z()));

  // 2. Without the collision term the arm runs into the sphere.
  RolloutResult blind;
  run(false, &blind);
  const double d_blind = clearance(blind);
  // 3. With it, the null space swings the arm around the sphere; the hand keeps its path.
  RolloutResult avoid;
  run(true, &avoid);
  const double d_avoid = clearance(avoid);
  std::printf("collision: sphere r = %.2f m; minimum arm clearance without avoidance %.3f m, with %.3f m "
              "(required %.3f m, cost acts below %.3f m)\n",
              kRadius, d_blind, d_avoid, kClearance, kInfluence);
  EXPECT_LT(d_blind, kClearance);
  EXPECT_GE(d_avoid, kClearance);
  // The hand keeps its straight path (the task); only the posture changes.
  const Vec3 a0 = avoid.x.col(0), a1 = avoid.target.col(0);
  double off_line = 0.0;
  for (int t = 0; t <= ro.steps; ++t) {
    const Vec3 x = avoid.x.col(t);
    const double s = std::clamp((x - a0).dot(a1 - a0) / (a1 - a0).squaredNorm(), 0.0, 1.0);
    off_line = std::max(off_line, (x - (a0 + s * (a1 - a0))).norm());
  }
  std::printf("collision: hand path off the straight line by at most %.2f mm with avoidance\n", 1e3 * off_line);
  EXPECT_LT(off_line, 2e-3);
  EXPECT_LT((avoid.x.col(ro.steps) - avoid.target.col(ro.steps - 1)).norm(), 1e-3);
}

// ---- Relative tasks.

TEST(HumanoidRelative, LeftHandInRightHandFrameTrackedWhileBothArmsMove) {
  const Model model = LoadUrdf(DefaultRobotPath());
  const int lg = model.BodyIndex("left_grasp"), rg = model.BodyIndex("right_grasp");
  auto rel_pos = std::make_shared<PositionTask>("left_in_right", BodyRef::Of(lg), BodyRef::Of(rg), BodyRef::Of(rg));
  auto rel_rot = std::make_shared<EulerTask>("left_in_right_rot", BodyRef::Of(lg), BodyRef::Of(rg));
  auto right = std::make_shared<PositionTask>("right_hand", BodyRef::Of(rg), BodyRef::World(), BodyRef::World());
  // The relative pose to hold: the hands' relative pose in a configuration with the hands
  // facing each other in front of the chest.
  Eigen::VectorXd q_ref = ArmsForward(model);
  SetJoint(model, q_ref, "left_shoulder_yaw", -0.6);
  SetJoint(model, q_ref, "right_shoulder_yaw", 0.6);
  Data data(model);
  ForwardKinematics(model, data, q_ref);
  Eigen::VectorXd rel0(3), rot0(3);
  rel_pos->Value(model, data, nullptr, rel0);
  rel_rot->Value(model, data, nullptr, rot0);
  const Vec3 p1 = data.X_WB[rg].translation() + Vec3(0.1, 0.0, 0.15);
  const Vec3 p2 = p1 + Vec3(-0.05, 0.15, 0.1);

  Controller c(model);
  c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
  // Start with the hands in that relative pose; the right hand travels to p1, then p2.
  const Eigen::VectorXd q0 = q_ref;
  c.Reset(q0);
  c.SetTasks({rel_pos, rel_rot, right}, {AttractorGains{6.0, 1.0}});
  c.SetViaPoints({c.MakeViaPoint(1.5, {{"left_in_right", rel0}, {"left_in_right_rot", rot0}, {"right_hand", p1}}),
                  c.MakeViaPoint(3.0, {{"right_hand", p2}})});  // relative pose unspecified: held
  RolloutOptions ro;
  ro.steps = 450;
  const RolloutResult r = Rollout(c, q0, ro);
  ExpectWithinLimits(c.ik(), r, "relative");
  // At every step the relative pose is held while both hands travel in the world.
  double worst_p = 0.0, worst_a = 0.0;
  for (int t = 0; t <= ro.steps; ++t) {
    ForwardKinematics(model, data, r.q.col(t));
    const Iso3 X_RL = data.X_WB[rg].inverse() * data.X_WB[lg];
    ForwardKinematics(model, data, q_ref);
    const Iso3 X_RL0 = data.X_WB[rg].inverse() * data.X_WB[lg];
    const auto [p, a] = PoseError(X_RL, X_RL0);
    worst_p = std::max(worst_p, p);
    worst_a = std::max(worst_a, a);
  }
  ForwardKinematics(model, data, r.q.col(0));
  const Vec3 l_a = data.X_WB[lg].translation(), r_a = data.X_WB[rg].translation();
  ForwardKinematics(model, data, r.q.col(ro.steps));
  const Vec3 l_b = data.X_WB[lg].translation(), r_b = data.X_WB[rg].translation();
  std::printf("relative: both hands moved %.3f / %.3f m; relative pose error at most %.3f mm, %.3f deg\n",
              (l_b - l_a).norm(), (r_b - r_a).norm(), 1e3 * worst_p, worst_a / kDeg);
  EXPECT_GT((l_b - l_a).norm(), 0.2);
  EXPECT_GT((r_b - r_a).norm(), 0.2);
  EXPECT_LT(worst_p, 1e-3);
  EXPECT_LT(worst_a, 0.5 * kDeg);
  EXPECT_LT((r_b - p2).norm(), 1e-3);
}

TEST(HumanoidRelative, CoordinatedBimanualObjectOnObject) {
  // Paper Fig. 6b: L1 (a cup) is in the left hand, L2 (a plate) in the right hand; the task
  // "L1 in L2" has Jacobian columns of both arms, and the movement uses both.
  Model model = LoadUrdf(DefaultRobotPath());
  const int lg = model.BodyIndex("left_grasp"), rg = model.BodyIndex("right_grasp");
  const Eigen::VectorXd q0 = ArmsForward(model);
  Data data(model);
  ForwardKinematics(model, data, q0);
  const int cup = test::AddObject(model, "cup", data.X_WB[lg]);
  const int plate = test::AddObject(model, "plate", data.X_WB[rg]);
  model.mutable_body(cup).saliency = 0.9;
  model.mutable_body(plate).saliency = 0.8;
  Data d2(model);
  ForwardKinematics(model, d2, q0);
  Attach(model, d2, cup, lg);
  Attach(model, d2, plate, rg);
  LinkedObjects links(2);
  links.Update(model);
  ASSERT_EQ(links.body(0), cup);
  ASSERT_EQ(links.body(1), plate);

  auto on_pos = std::make_shared<PositionTask>("L1_in_L2", BodyRef::Linked(0), BodyRef::Linked(1), BodyRef::Linked(1));
  auto on_rot = std::make_shared<EulerTask>("L1_in_L2_rot", BodyRef::Linked(0), BodyRef::Linked(1));
  // Target: the cup 12 cm from the plate along the plate's −z (the grasp z runs along the
  // fingers), turned like the plate.
  const Eigen::Vector3d target_pos(0.0, 0.0, -0.12), target_rot(0.0, 0.0, 0.0);
  Controller c(model);
  c.SetLinkedObjects(&links);
  c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
  c.Reset(q0);
  c.SetTasks({on_pos, on_rot}, {AttractorGains{5.0, 1.0}});
  // Both arms' columns are in the task Jacobian.
  const Eigen::MatrixXd& J = c.jacobian();
  const int l_sh = model.CoordinateIndex("left_shoulder_pitch"), r_sh = model.CoordinateIndex("right_shoulder_pitch");
  EXPECT_GT(J.col(l_sh).norm(), 1e-3);
  EXPECT_GT(J.col(r_sh).norm(), 1e-3);
  c.SetViaPoints({c.MakeViaPoint(1.5, {{"L1_in_L2", target_pos}, {"L1_in_L2_rot", target_rot}})});
  RolloutOptions ro;
  ro.steps = 400;
  const RolloutResult r = Rollout(c, q0, ro);
  ExpectWithinLimits(c.ik(), r, "bimanual");
  Data df(model);
  ForwardKinematics(model, df, r.q.col(ro.steps));
  Iso3 X_target = Iso3::Identity();
  X_target.translation() = target_pos;
  const auto [ep, er] = PoseError(df.X_WB[plate].inverse() * df.X_WB[cup], X_target);
  auto arm_motion = [&](const std::string& side) {
    double s = 0.0;
    for (const char* j : {"_shoulder_pitch", "_shoulder_roll", "_shoulder_yaw", "_elbow"}) {
      const int i = model.CoordinateIndex(side + j);
      s += std::abs(r.q(i, ro.steps) - r.q(i, 0));
    }
    return s;
  };
  std::printf("bimanual: cup in plate error %.3f mm, %.3f deg; arm motion left %.2f rad, right %.2f rad\n", 1e3 * ep,
              er / kDeg, arm_motion("left"), arm_motion("right"));
  EXPECT_LT(ep, 1e-3);
  EXPECT_LT(er, 0.5 * kDeg);
  EXPECT_GT(arm_motion("left"), 0.1);
  EXPECT_GT(arm_motion("right"), 0.1);
}

// ---- Allocation with the benchmark's task set.

// The benchmark's task set: both grasp frames (position and Euler angles), gaze on the red cup,
// joint limits and the hands and forearms against table, obstacle and torso in the null space;
// one via-point moving both hands. `shift` moves the targets (another movement).
struct FullTaskSet {
  std::unique_ptr<Model> model;
  std::unique_ptr<Controller> controller;
  int num_pairs = 0;
};

FullTaskSet MakeFullTaskSet(double shift = 0.0) {
  FullTaskSet f;
  f.model = std::make_unique<Model>(LoadUrdf(DefaultRobotPath()));
  Model& model = *f.model;
  const Scene scene = LoadScene(SceneDirectory() + "/stack_obstacle.json");
  AddScene(model, scene);
  const CollisionModel cmodel(model);
  PairFilter filter;
  filter.bodies = {"left_hand", "right_hand", "left_forearm", "right_forearm"};
  filter.others = {"table", "obstacle", "torso"};
  const std::vector<int> pairs = cmodel.SelectPairs(model, filter);
  f.num_pairs = static_cast<int>(pairs.size());
  f.controller = std::make_unique<Controller>(model);
  Controller& c = *f.controller;
  c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
  c.AddSecondaryCost(std::make_shared<CollisionCost>(cmodel, 0.1, 0.2, pairs));
  std::vector<std::shared_ptr<const Task>> tasks;
  for (const char* side : {"left", "right"}) {
    const int g = model.BodyIndex(std::string(side) + "_grasp");
    tasks.push_back(std::make_shared<PositionTask>(std::string(side) + "_pos", BodyRef::Of(g), BodyRef::World(), BodyRef::World()));
    tasks.push_back(std::make_shared<EulerTask>(std::string(side) + "_rot", BodyRef::Of(g), BodyRef::World()));
  }
  tasks.push_back(std::make_shared<GazeTask>("gaze", BodyRef::Of(model.BodyIndex("head_camera")),
                                             BodyRef::Of(model.BodyIndex("cup_red"))));
  Eigen::VectorXd q0 = ArmsForward(model);
  SetJoint(model, q0, "head_tilt", 0.6);
  c.Reset(q0);
  c.SetTasks(tasks);
  Eigen::VectorXd x(c.task_dim());
  c.CurrentTaskValues(x);
  ViaPoint p;
  p.time = 1.0;
  p.target = x;
  p.target.segment<3>(0) += Eigen::Vector3d(0.1, -0.05 + shift, 0.1);
  p.target.segment<3>(6) += Eigen::Vector3d(0.1, 0.05 + shift, 0.1);
  p.target.tail<2>().setZero();
  c.SetViaPoints({p});
  return f;
}

TEST(HumanoidController, NoHeapAllocationPerStepWithFullTaskSet) {
  FullTaskSet f = MakeFullTaskSet();
  EXPECT_GE(f.num_pairs, 8);
  Controller& c = *f.controller;
  for (int k = 0; k < 5; ++k) c.Step(0.01);
  const test::Allocations a = test::CountAllocations([&] {
    for (int k = 0; k < 200; ++k) c.Step(0.01);
  });
  EXPECT_EQ(a.operator_new, 0);
  EXPECT_EQ(a.malloc, 0);
  EXPECT_LT(c.task_error().norm(), 0.05);
}

TEST(HumanoidController, ClonesSteppedInTwoThreadsMatchSerialBitForBit) {
  // Two clones of one controller (their own Data, scratch, IK workspace and CollisionData),
  // one moving on to other targets, stepped at once in two threads: the same joint
  // trajectories, bit for bit, as stepping them one after the other; the original is untouched.
  FullTaskSet f = MakeFullTaskSet();
  Controller& base = *f.controller;
  for (int k = 0; k < 5; ++k) base.Step(0.01);
  const Eigen::VectorXd q_base = base.q();
  FullTaskSet other = MakeFullTaskSet(0.08);
  const Eigen::MatrixXd other_targets = other.controller->attractor().resolved_targets();
  auto run = [](Controller& c, Eigen::MatrixXd& out) {
    out.resize(c.nq(), 150);
    for (int k = 0; k < 150; ++k) out.col(k) = c.Step(0.01);
  };
  auto make_pair = [&] {
    std::pair<Controller, Controller> p{base.Clone(), base.Clone()};
    p.second.SetViaPointTargets(other_targets);
    return p;
  };
  auto serial = make_pair();
  Eigen::MatrixXd qa, qb;
  run(serial.first, qa);
  run(serial.second, qb);
  EXPECT_GT((qa.col(149) - qb.col(149)).norm(), 0.05);  // the two clones really differ
  auto parallel = make_pair();
  Eigen::MatrixXd pa, pb;
  std::thread ta([&] { run(parallel.first, pa); });
  std::thread tb([&] { run(parallel.second, pb); });
  ta.join();
  tb.join();
  EXPECT_EQ(pa, qa);
  EXPECT_EQ(pb, qb);
  EXPECT_EQ(base.q(), q_base);
  // The clone's collision cost has its own CollisionData.
  const auto* cost_base = dynamic_cast<const CollisionCost*>(base.secondary_costs()[1].get());
  const auto* cost_clone = dynamic_cast<const CollisionCost*>(serial.first.secondary_costs()[1].get());
  ASSERT_NE(cost_base, nullptr);
  ASSERT_NE(cost_clone, nullptr);
  EXPECT_NE(cost_base, cost_clone);
  EXPECT_NE(&const_cast<CollisionCost*>(cost_base)->collision_data(),
            &const_cast<CollisionCost*>(cost_clone)->collision_data());
}

}  // namespace
}  // namespace motif
