// Fuzz target: demonstration CSV text → ParseDemonstrations, then the lookups `motif learn`
// makes before learning (object names, time spans, interpolated poses).
#include "solver/learning/demonstrations.h"
#include "tests/fuzz/fuzz_common.h"

#include <cmath>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = motif::fuzz::Text(data, size);
  motif::learning::DemonstrationSet set;
  if (!motif::fuzz::Accepts([&] { set = motif::learning::ParseDemonstrations(text, "fuzz.csv"); })) return 0;
  set.ObjectNames();
  for (const motif::learning::Demonstration& d : set.demos) {
    const double t0 = d.StartTime(), t1 = d.EndTime();
    for (const auto& [name, track] : d.objects) {
      const Eigen::Isometry3d X = track.PoseAt(0.5 * (t0 + t1));
      if (!X.matrix().allFinite()) std::abort();  // accepted input must give finite poses
    }
  }
  return 0;
}
