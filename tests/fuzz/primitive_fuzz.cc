// Fuzz target: primitive JSON → ParsePrimitive; an accepted primitive must survive its own
// writer: ParsePrimitive(FormatPrimitive(p)) succeeds (the writer never writes what the
// reader refuses).
#include "solver/learning/primitive.h"
#include "tests/fuzz/fuzz_common.h"

#include <cstdio>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = motif::fuzz::Text(data, size);
  motif::learning::Primitive p;
  if (!motif::fuzz::Accepts([&] { p = motif::learning::ParsePrimitive(text, "fuzz.primitive.json"); })) return 0;
  p.StandardDeviation();
  try {
    motif::learning::ParsePrimitive(motif::learning::FormatPrimitive(p), "round-trip.primitive.json");
  } catch (const motif::InputError& e) {
    std::fprintf(stderr, "accepted primitive does not survive FormatPrimitive: %s\n", e.what());
    std::abort();
  }
  return 0;
}
