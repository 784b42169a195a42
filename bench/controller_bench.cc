// The whole-body controller on the bundled humanoid in the stack_obstacle scene.
//
// Task set: both grasp frames' world position and Euler angles (12
// rows) and the gaze of head_camera at cup_red (2 rows): 14 rows over 23 coordinates.
// Secondary costs: joint limits and collision proximity (margin 0.1 m) over the body pairs
// {left,right}_{hand,forearm} × {table, obstacle, torso} (counter `pairs`). Start: the scene's
// q0 with both arms forward over the table; one via-point moves both hands by 10 cm.
//
// IkStep/humanoid: one Controller::Step from a fixed measured state: attractor step, forward
//   kinematics, 14 task rows with Jacobians, the pairs' distances and proximity gradient,
//   the joint-limit gradient, the damped weighted pseudo-inverse (Cholesky of the 14 × 14
//   matrix), the null-space term and the limit handling. µs per step.
// IkStep/humanoid_no_collision: the same without the collision cost (its share of the step).
// Rollout/humanoid: Rollout() of 1000 steps (10 s at 10 ms) into a reused RolloutResult with
//   the per-step record for the adjoint (J_t, L_t, y_t, …). ms per rollout.
// Rollout/humanoid_no_record: the same without the per-step record.
#include "model/collision.h"
#include "model/kinematics.h"
#include "model/model.h"
#include "model/scene.h"
#include "model/tasks.h"
#include "solver/collision_cost.h"
#include "solver/controller.h"
#include "solver/rollout.h"
#include "solver/secondary_cost.h"

#include <benchmark/benchmark.h>

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace motif {
namespace {

struct ControllerSetup {
  Model model;
  Eigen::VectorXd q0;
  std::unique_ptr<Controller> controller;
  std::vector<ViaPoint> via_points;
  int pairs = 0, shape_pairs = 0, shape_pairs_near = 0;

  explicit ControllerSetup(bool collision = true) {
    model = LoadUrdf(DefaultRobotPath());
    const Scene scene = LoadScene(SceneDirectory() + "/stack_obstacle.json");
    AddScene(model, scene);
    q0 = SceneStartConfiguration(model, scene);
    for (const char* side : {"left", "right"}) {
      q0[model.CoordinateIndex(std::string(side) + "_shoulder_pitch")] = -0.9;
      q0[model.CoordinateIndex(std::string(side) + "_elbow")] = -0.9;
    }
    // The reactive controller needs distances to a micrometre, not the 1e-12 m that the
    // finite-difference tests of the proximity gradient need (CollisionOptions default).
    CollisionOptions copt;
    copt.gjk_tolerance = 1e-6;
    const CollisionModel cmodel(model, copt);
    PairFilter filter;
    filter.bodies = {"left_hand", "right_hand", "left_forearm", "right_forearm"};
    filter.others = {"table", "obstacle", "torso"};
    const std::vector<int> selected = cmodel.SelectPairs(model, filter);
    pairs = static_cast<int>(selected.size());
    {  // how many shape pairs the proximity cost evaluates exactly at q0 (bounding spheres < margin)
      Data data(model);
      ForwardKinematics(model, data, q0);
      CollisionData cdata(cmodel);
      for (int p : selected) {
        const CollisionPair& cp = cmodel.pairs()[p];
        for (int k = cp.first_shape_pair; k < cp.first_shape_pair + cp.num_shape_pairs; ++k) {
          cdata.shape_results[k].exact = false;
          ++shape_pairs;
        }
      }
      ComputeDistances(cmodel, data, cdata, std::span<const int>(selected), 0.1);
      for (int p : selected) {
        const CollisionPair& cp = cmodel.pairs()[p];
        for (int k = cp.first_shape_pair; k < cp.first_shape_pair + cp.num_shape_pairs; ++k)
          shape_pairs_near += cdata.shape_results[k].exact ? 1 : 0;
      }
    }

    controller = std::make_unique<Controller>(model);
    Controller& c = *controller;
    c.AddSecondaryCost(std::make_shared<JointLimitCost>(model));
    if (collision) c.AddSecondaryCost(std::make_shared<CollisionCost>(cmodel, 0.1, 1.0, selected));
    if (!collision) pairs = 0;
    std::vector<std::shared_ptr<const Task>> tasks;
    for (const char* side : {"left", "right"}) {
      const std::string s(side);
      const int g = model.BodyIndex(s + "_grasp");
      tasks.push_back(std::make_shared<PositionTask>(s + "_position", BodyRef::Of(g), BodyRef::World(), BodyRef::World()));
      tasks.push_back(std::make_shared<EulerTask>(s + "_orientation", BodyRef::Of(g), BodyRef::World()));
    }
    tasks.push_back(std::make_shared<GazeTask>("gaze", BodyRef::Of(model.BodyIndex("head_camera")),
                                               BodyRef::Of(model.BodyIndex("cup_red"))));
    c.Reset(q0);
    c.SetTasks(tasks);
    Eigen::VectorXd x(c.task_dim());
    c.CurrentTaskValues(x);
    via_points = {c.MakeViaPoint(1.0, {{"left_position", Eigen::Vector3d(x.segment<3>(0) + Eigen::Vector3d(0.1, 0.0, 0.05))},
                                       {"right_position", Eigen::Vector3d(x.segment<3>(6) + Eigen::Vector3d(0.1, 0.0, 0.05))},
                                       {"gaze", Eigen::Vector2d::Zero()}})};
    c.SetViaPoints(via_points);
  }
};

ControllerSetup& Setup(bool collision = true) {
  static ControllerSetup with(true), without(false);
  return collision ? with : without;
}

void IkStepBench(benchmark::State& state, bool collision) {
  ControllerSetup& s = Setup(collision);
  Controller& c = *s.controller;
  c.Reset(s.q0);
  c.SetViaPoints(s.via_points);
  for (int k = 0; k < 10; ++k) c.Step(s.q0, 0.01);
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.Step(s.q0, 0.01).data());
  }
  state.counters["rows"] = c.task_dim();
  state.counters["nq"] = c.nq();
  state.counters["pairs"] = s.pairs;
  state.counters["shape_pairs"] = s.shape_pairs;
  state.counters["shape_pairs_near"] = s.shape_pairs_near;
}
void BM_IkStepHumanoid(benchmark::State& state) { IkStepBench(state, true); }
void BM_IkStepHumanoidNoCollision(benchmark::State& state) { IkStepBench(state, false); }
BENCHMARK(BM_IkStepHumanoid)->Name("IkStep/humanoid")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkStepHumanoidNoCollision)->Name("IkStep/humanoid_no_collision")->Unit(benchmark::kMicrosecond);

void RolloutBench(benchmark::State& state, bool record) {
  ControllerSetup& s = Setup();
  Controller& c = *s.controller;
  c.Reset(s.q0);
  c.SetViaPoints(s.via_points);
  RolloutOptions ro;
  ro.steps = 1000;
  ro.dt = 0.01;
  ro.record = record;
  RolloutResult r;
  Rollout(c, s.q0, Eigen::VectorXd(), ro, &r);
  for (auto _ : state) {
    Rollout(c, s.q0, Eigen::VectorXd(), ro, &r);
    benchmark::DoNotOptimize(r.q.data());
  }
  state.counters["steps"] = ro.steps;
  state.counters["saturated_steps"] = r.saturated_steps;
  state.counters["scaled_steps"] = r.scaled_steps;
  state.counters["pairs"] = s.pairs;
}
void BM_RolloutHumanoid(benchmark::State& state) { RolloutBench(state, true); }
void BM_RolloutHumanoidNoRecord(benchmark::State& state) { RolloutBench(state, false); }
BENCHMARK(BM_RolloutHumanoid)->Name("Rollout/humanoid")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RolloutHumanoidNoRecord)->Name("Rollout/humanoid_no_record")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace motif
