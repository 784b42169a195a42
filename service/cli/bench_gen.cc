// motif bench-gen: a seeded request set for one scene (service/batch/generate.h).
#include "service/batch/generate.h"
#include "service/cli/command.h"

#include <cstdio>

namespace motif::cli {
namespace {

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<batch::GenerateOptions>();
  app.add_option("--scene", o->scene, "scene file whose placements are varied")->required();
  app.add_option("--count", o->count, "number of requests")->required();
  app.add_option("--seed", o->seed, "seed; problem i uses std::mt19937(seed*1000003+i)")->required();
  app.add_option("--out", o->out, "directory to write the requests, the primitive and generation.json to")->required();
  app.add_option("--request", o->request,
                 "template request (default: the shipped request in service/requests/ that uses the scene)");
  app.footer(
      "Variations (uniform): objects x,y +/-0.04 m; obstacles x,y +/-0.03 m, yaw +/-0.35 rad, size x[0.8,1.2]\n"
      "(horizontal and height separately); every revolute joint of the start posture +/-0.1 rad. Draws with\n"
      "overlapping objects or a start that cannot be built are redrawn. Exit status 2 for bad input.");
  return [o] {
    const auto files = batch::GenerateRequests(*o);
    std::printf("%zu requests in %s (generation.json lists the draws)\n", files.size(), o->out.c_str());
    return 0;
  };
}

MOTIF_COMMAND("bench-gen", "generate a seeded set of requests for one scene, for motif bench", Setup);

}  // namespace
}  // namespace motif::cli
