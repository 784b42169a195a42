// Fuzz target: scene files (JSON text → ParseScene), then what every command does with a
// scene: add it to the bundled humanoid, take its start configuration, build the collision
// model (where absurd shape sizes used to crash libccd).
#include "model/collision.h"
#include "model/scene.h"
#include "tests/fuzz/fuzz_common.h"

namespace {
const motif::Model& Humanoid() {
  static const motif::Model model = motif::LoadUrdf(motif::DefaultRobotPath());
  return model;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = motif::fuzz::Text(data, size);
  motif::Scene scene;
  if (!motif::fuzz::Accepts([&] { scene = motif::ParseScene(text, "fuzz_scene.json"); })) return 0;
  motif::fuzz::Accepts([&] {
    motif::Model model = Humanoid();
    motif::AddScene(model, scene);
    motif::SceneStartConfiguration(model, scene);
    const motif::CollisionModel collision(model);
  });
  return 0;
}
