// Learning a primitive end to end: CSV text → demonstrations → task space → DTW → GMM (BIC) →
// GMR → primitive JSON. Learn/10x300: 10 tutor demonstrations of 300 samples each (3 s at
// 100 Hz) of the stacking task; target ≤ 100 ms.
#include "solver/learning/learn.h"
#include "solver/learning/tutor.h"

#include <benchmark/benchmark.h>

namespace {

using namespace motif::learning;

std::string DemonstrationText(TutorTask task, int count, int samples) {
  TutorSetup s;
  s.l1 = "cup_red";
  s.l2 = "cup_blue";
  s.X_W1.translation() = Eigen::Vector3d(0.42, 0.22, 0.75);
  s.X_W2.translation() = Eigen::Vector3d(0.44, -0.02, 0.75);
  s.goal = Eigen::Vector3d(0.0, 0.0, 0.12);
  TutorOptions o;
  o.task = task;
  o.count = count;
  o.seed = 1;
  o.duration = (samples - 1) / o.rate;
  o.duration_spread = 0.0;  // every demonstration has exactly `samples` samples
  return FormatDemonstrations(Tutor(s, o).Generate());
}

void Learn(benchmark::State& state, TutorTask task, int count, int samples) {
  const std::string csv = DemonstrationText(task, count, samples);
  int components = 0;
  for (auto _ : state) {
    const DemonstrationSet set = ParseDemonstrations(csv, "bench.csv");
    TaskSpace space;
    space.l1 = "cup_red";
    space.l2 = "cup_blue";
    LearnOptions options;
    const std::vector<Demonstration> demos = PrepareDemonstrations(set, space, options);
    space = ChooseTaskSpace(demos, space.l1, space.l2, set.source);
    const LearnResult r = LearnFromTrajectories(ProjectDemonstrations(demos, space, set.source), space, options,
                                                set.source);
    std::string json = FormatPrimitive(r.primitive);
    benchmark::DoNotOptimize(json);
    components = r.primitive.gmm.components();
  }
  state.counters["components"] = components;
}

// Registered by name so that the benchmark is called exactly "Learn/10x300".
const bool kRegistered = [] {
  benchmark::RegisterBenchmark("Learn/10x300", [](benchmark::State& s) { Learn(s, TutorTask::kStack, 10, 300); })
      ->Unit(benchmark::kMillisecond);
  // The rotate task has 5 components (x, y, z, θ, φ): a 6-D mixture.
  benchmark::RegisterBenchmark("LearnRotate/10x300", [](benchmark::State& s) { Learn(s, TutorTask::kRotate, 10, 300); })
      ->Unit(benchmark::kMillisecond);
  return true;
}();

}  // namespace
