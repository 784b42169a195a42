// Fuzz target: URDF text → ParseUrdf (both mimic conventions), then the collision model.
#include "model/collision.h"
#include "model/model.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = motif::fuzz::Text(data, size);
  motif::Model model;
  if (!motif::fuzz::Accepts([&] { model = motif::ParseUrdf(text, "fuzz.urdf"); })) return 0;
  motif::fuzz::Accepts([&] { const motif::CollisionModel collision(model); });
  motif::LoadOptions kdl;
  kdl.couple_mimic = false;
  motif::fuzz::Accepts([&] { motif::ParseUrdf(text, "fuzz.urdf", kdl); });
  return 0;
}
