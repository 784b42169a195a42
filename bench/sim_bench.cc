// Bullet simulation of the bundled humanoid and its scene (sim/world.h, service/execute.h).
//
// Sim/step/<scene>: one 1 ms physics step of the humanoid (a btMultiBody of 31 links with the
//   default computed-torque servo on every joint, limit constraints near the limits) and the
//   scene's objects on the table, holding the start pose; time per step (µs) and
//   real_time_factor = 1 ms / CPU time per step.
// Sim/step/<scene>/motors: the same with the previous configuration as peer: Bullet joint
//   motors (one constraint row per joint), a dynamic table, objects that never sleep.
// Sim/closed_loop/<request>: the whole execution of a shipped request at its primitive-mean
//   via-points (reach, grasp, movement, release, retract, 1 s settling): controller at 100 Hz
//   against physics at 1 kHz, state read back every control step, clearance queries every
//   control step; counters real_time_factor (simulated / wall time of the execution; target
//   ≥ 20), cpu_real_time_factor (simulated / the execution thread's CPU time) and sim_s.
//   The session's set-up (building the movement problem) is not part of either factor.
// Sim/closed_loop/<request>/motors: the same with the previous configuration (above).
#include "model/kinematics.h"
#include "model/model.h"
#include "model/scene.h"
#include "service/execute.h"
#include "service/movement_request.h"
#include "sim/world.h"

#include <benchmark/benchmark.h>

#include <string>

namespace motif {
namespace {

std::string SourceDir() { return MOTIF_SOURCE_DIR_BENCH; }

sim::WorldOptions Previous() {
  sim::WorldOptions o;
  o.actuation = sim::WorldOptions::Actuation::kServo;
  o.static_table = false;
  o.sleeping = false;
  return o;
}

void SimStep(benchmark::State& state, const std::string& scene_file, bool previous) {
  Model model = LoadUrdf(DefaultRobotPath());
  const Scene scene = LoadScene(SceneDirectory() + "/" + scene_file);
  AddScene(model, scene);
  const Eigen::VectorXd q0 = SceneStartConfiguration(model, scene);
  sim::World world(model, scene, q0, previous ? Previous() : sim::WorldOptions());
  world.Step(100);  // settle the contacts first
  for (auto _ : state) world.Step();
  state.counters["real_time_factor"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * world.options().time_step, benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(SimStep, stack_left, std::string("stack_left.json"), false)
    ->Name("Sim/step/stack_left")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(SimStep, stack_left_motors, std::string("stack_left.json"), true)
    ->Name("Sim/step/stack_left/motors")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(SimStep, bimanual_stack, std::string("bimanual_stack.json"), false)
    ->Name("Sim/step/bimanual_stack")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(SimStep, bimanual_stack_motors, std::string("bimanual_stack.json"), true)
    ->Name("Sim/step/bimanual_stack/motors")
    ->Unit(benchmark::kMicrosecond);

void ClosedLoop(benchmark::State& state, const std::string& request_name, bool previous) {
  const MovementRequest request = LoadRequest(SourceDir() + "/service/requests/" + request_name + ".json");
  const Eigen::MatrixXd vias = MeanViaPoints(*BuildSession(request));
  ExecuteOptions options;
  if (previous) options.world = Previous();
  double sim_s = 0.0, wall_s = 0.0, cpu_s = 0.0;
  for (auto _ : state) {
    const nlohmann::json outcome = ExecuteRequest(request, vias, options);
    sim_s += outcome["sim_time_s"].get<double>();
    wall_s += outcome["wall_time_s"].get<double>();
    cpu_s += outcome["cpu_time_s"].get<double>();
    benchmark::DoNotOptimize(outcome);
  }
  state.counters["real_time_factor"] = wall_s > 0 ? sim_s / wall_s : 0.0;
  state.counters["cpu_real_time_factor"] = cpu_s > 0 ? sim_s / cpu_s : 0.0;
  state.counters["sim_s"] = sim_s / static_cast<double>(state.iterations());
}
BENCHMARK_CAPTURE(ClosedLoop, stack_left, std::string("stack_left"), false)
    ->Name("Sim/closed_loop/stack_left")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(ClosedLoop, stack_left_motors, std::string("stack_left"), true)
    ->Name("Sim/closed_loop/stack_left/motors")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(ClosedLoop, stack_obstacle, std::string("stack_obstacle"), false)
    ->Name("Sim/closed_loop/stack_obstacle")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(ClosedLoop, stack_obstacle_motors, std::string("stack_obstacle"), true)
    ->Name("Sim/closed_loop/stack_obstacle/motors")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace motif
