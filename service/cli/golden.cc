// motif golden: regenerate (or check) the cost regression values of the shipped requests.
#include "model/error.h"
#include "model/safe_io.h"
#include "service/cli/command.h"
#include "service/regression.h"
#include "solver/optim/backend.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace motif::cli {
namespace {

struct GoldenOptions {
  std::string write;
  std::string backends;
};

int RunGolden(const GoldenOptions& o) {
  std::vector<std::string> backends = opt::BackendNames();
  if (!o.backends.empty()) {
    backends.clear();
    std::string b;
    for (char ch : o.backends + ",") {
      if (ch == ',') {
        if (!b.empty()) backends.push_back(opt::CanonicalBackendName(b));
        b.clear();
      } else {
        b += ch;
      }
    }
  }
  nlohmann::json golden;
  const auto requests = ShippedRequests();
  for (std::size_t i = 0; i < requests.size(); ++i) {
    const std::string name = std::filesystem::path(requests[i]).stem().string();
    std::fprintf(stderr, "[%zu/%zu] %s\n", i + 1, requests.size(), name.c_str());
    golden[name] = RegressionEntry(requests[i], backends, true);
  }
  const std::string out = o.write.empty() ? GoldenPath() : o.write;
  WriteFileAtomic(out, golden.dump(2) + "\n", "golden file");
  std::fprintf(stderr, "wrote %s\n", out.c_str());
  return 0;
}

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<GoldenOptions>();
  app.add_option("--write", o->write, "golden file to write (default: tests/data/golden/movement_costs.json in the source tree)");
  app.add_option("--backends", o->backends, "comma-separated backends (default: all)");
  app.footer("Review the diff of the golden file before committing it: it is the cost regression of ctest.");
  return [o] { return RunGolden(*o); };
}

MOTIF_COMMAND("golden", "regenerate the cost regression values of the shipped requests (every backend)", Setup);

}  // namespace
}  // namespace motif::cli
