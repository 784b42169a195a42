// Fuzz target: movement requests (JSON text → ParseJson → ParseRequest). Relative scene and
// primitive paths resolve against service/requests, so the shipped files are reachable.
#include "model/json_input.h"
#include "service/movement_request.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = motif::fuzz::Text(data, size);
  motif::fuzz::Accepts([&] {
    const nlohmann::json j = motif::ParseJson(text, "fuzz_request.json");
    motif::ParseRequest(j, "fuzz_request.json", MOTIF_SOURCE_DIR "/service/requests");
  });
  return 0;
}
