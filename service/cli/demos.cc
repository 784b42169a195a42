// motif demos: synthetic, human-like demonstrations of stacking or rotating objects of a scene.
#include "model/error.h"
#include "model/input_limits.h"
#include "model/scene.h"
#include "service/cli/command.h"
#include "solver/learning/tutor.h"

#include <cstdio>

namespace motif::cli {
namespace {

using namespace motif::learning;

struct DemosOptions {
  std::string scene;
  std::string task = "stack";
  std::string l1, l2;
  std::string output;
  int count = 10;
  unsigned seed = 1;
  double rate = 100.0;
  double duration = 3.0;
  double noise = 0.0005;
  bool continuous = false;
};

int RunDemos(const DemosOptions& o) {
  // Movements last up to 1.4 × --duration (the tutor's spread is clamped to ±40%).
  const double planned = static_cast<double>(o.count) * o.rate * o.duration * 1.4;
  if (planned > limits::kMaxDemoSamples) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "--count × --rate × --duration: about %.3g pose samples, more than the limit of %.0f "
                  "(limits::kMaxDemoSamples)",
                  planned, limits::kMaxDemoSamples);
    throw InputError(buf);
  }
  const TutorTask task = ParseTutorTask(o.task, "--task");
  const Scene scene = LoadScene(o.scene);
  TutorOptions options;
  options.task = task;
  options.count = o.count;
  options.seed = o.seed;
  options.rate = o.rate;
  options.duration = o.duration;
  options.noise = o.noise;
  options.continuous = o.continuous;
  const Tutor tutor(SetupFromScene(scene, o.l1, o.l2, task), options);
  const DemonstrationSet set = tutor.Generate();
  SaveDemonstrations(set, o.output);

  int samples = 0;
  for (const Demonstration& d : set.demos) samples += d.Object(o.l1, "tutor").size();
  std::printf("wrote %d %s demonstration%s of '%s' relative to '%s' (scene '%s', seed %u) to %s\n", o.count,
              TutorTaskName(task), o.count == 1 ? "" : "s", o.l1.c_str(), o.l2.c_str(), scene.name.c_str(), o.seed,
              o.output.c_str());
  std::printf("  %d pose samples per object at %.0f Hz%s\n", samples, o.rate,
              o.continuous ? ", as one continuous recording (no demo column)" : "");
  return 0;
}

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<DemosOptions>();
  app.add_option("--scene", o->scene, "scene JSON file")->required();
  app.add_option("--task", o->task, "stack (lift, carry, lower L1 onto L2) or rotate (tip L1 over beside L2)");
  app.add_option("--l1", o->l1, "the moved object")->required();
  app.add_option("--l2", o->l2, "the reference object")->required();
  app.add_option("-o,--output", o->output, "demonstration CSV to write")->required();
  app.add_option("--count", o->count, "number of demonstrations (default 10)")->check(CLI::Range(1, limits::kMaxDemonstrations));
  app.add_option("--seed", o->seed, "random seed (default 1); the output is a function of it");
  app.add_option("--rate", o->rate, "sample rate in Hz (default 100; at most 1000)")
      ->check(CLI::PositiveNumber)
      ->check(CLI::Range(0.0, limits::kMaxSampleRate));
  app.add_option("--duration", o->duration, "nominal movement duration in s (default 3; at most 600)")
      ->check(CLI::PositiveNumber)
      ->check(CLI::Range(0.0, limits::kMaxDuration));
  app.add_option("--noise", o->noise, "sensor noise per position coordinate in m (default 0.0005; at most 1)")
      ->check(CLI::NonNegativeNumber)
      ->check(CLI::Range(0.0, 1.0));
  app.add_flag("--continuous", o->continuous,
               "one continuous recording (rests between movements, objects reset out of view) instead of "
               "separate demonstrations");
  return [o] { return RunDemos(*o); };
}

MOTIF_COMMAND("demos", "synthetic human-like demonstrations (stack or rotate) in a scene, written as CSV", Setup);

}  // namespace
}  // namespace motif::cli
