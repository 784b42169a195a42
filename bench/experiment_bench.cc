// The paper's experiments end to end (service/experiment.h), outside ctest: wall time of each
// `motif experiment` run (demonstrations, learning, server start, the chart in Bullet) and the
// execution's real-time factor.
//   Experiment/<name>/realtime   paced at 1x like a robot: the wall time of a run; stall_s
//                                (goal 0) and the optimisation time while reaching
//   Experiment/<name>/fast       unpaced (--speed 0): the execution's real-time factor by wall
//                                and by CPU time; the robot holds at the imitation node until
//                                the answer arrives (counted in stall_s)
// Each run starts its own `motif serve` (beside this binary) on a domain of 220-229.
//   ./build/motif_bench --benchmark_filter='Experiment/' --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include "service/experiment.h"

#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace {

std::string MotifBeside() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  buf[n > 0 ? n : 0] = 0;
  return (std::filesystem::path(buf).parent_path() / "motif").string();
}

void BM_Experiment(benchmark::State& state, const std::string& name, double speed) {
  if (!std::getenv("CYCLONEDDS_URI"))
    setenv("CYCLONEDDS_URI", ("file://" + std::string(MOTIF_SOURCE_DIR_BENCH) + "/service/dds/cyclonedds-loopback.xml").c_str(), 1);
  motif::ExperimentOptions o;
  o.name = name;
  o.speed = speed;
  o.motif_exe = MotifBeside();
  o.out = (std::filesystem::temp_directory_path() / ("motif_bench_experiment_" + std::to_string(getpid()))).string();
  double sim = 0, wall = 0, stall = 0, opt = 0, rtf = 0, rtf_cpu = 0;
  bool ok = true;
  for (auto _ : state) {
    const nlohmann::json r = motif::RunExperiment(o);
    ok = ok && r["success"].get<bool>();
    const nlohmann::json rec = nlohmann::json::parse(std::ifstream(o.out + "/record.json"));
    sim += r["sim_time_s"].get<double>();
    wall += r["wall_time_s"].get<double>();
    stall += r["stall_s"].get<double>();
    opt += r["optimisation_time_s"].is_number() ? r["optimisation_time_s"].get<double>() : 0.0;
    rtf += rec["outcome"]["real_time_factor"].get<double>();
    rtf_cpu += rec["outcome"]["cpu_real_time_factor"].get<double>();
  }
  std::filesystem::remove_all(o.out);
  if (!ok) state.SkipWithError("the experiment failed");
  const double n = static_cast<double>(state.iterations());
  state.counters["sim_s"] = sim / n;
  state.counters["run_wall_s"] = wall / n;
  state.counters["stall_s"] = stall / n;
  state.counters["optimisation_s"] = opt / n;
  state.counters["exec_rtf_wall"] = rtf / n;
  state.counters["exec_rtf_cpu"] = rtf_cpu / n;
}

void Register() {
  for (const char* name : {"stack", "stack-obstacle", "rotate", "bimanual"})
    for (const auto& [label, speed] : {std::pair<const char*, double>{"realtime", 1.0}, {"fast", 0.0}})
      benchmark::RegisterBenchmark((std::string("Experiment/") + name + "/" + label).c_str(), BM_Experiment, std::string(name),
                                   speed)
          ->Iterations(1)
          ->Unit(benchmark::kSecond)
          ->UseRealTime();
}

const int registered = (Register(), 0);

}  // namespace
