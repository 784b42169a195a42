// The `motif` executable: one binary, one sub-command per file in this folder.
#include "service/cli/command.h"

#include "model/error.h"

#include <algorithm>
#include <cstdio>
#include <exception>

namespace motif::cli {
std::vector<Command>& Registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace motif::cli

int main(int argc, char** argv) {
  using namespace motif::cli;
  CLI::App app{"motif: learn object-movement skills from demonstrations and reproduce them on a humanoid"};
  app.require_subcommand(1);
  auto& commands = Registry();
  std::sort(commands.begin(), commands.end(),
            [](const Command& a, const Command& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, Runner>> runners;
  for (auto& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    runners.emplace_back(sub, c.setup(*sub));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  for (auto& [sub, run] : runners) {
    if (!sub->parsed()) continue;
    try {
      return run();
    } catch (const motif::InputError& e) {
      std::fprintf(stderr, "motif %s: error: %s\n", sub->get_name().c_str(), e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "motif %s: internal error: %s\n", sub->get_name().c_str(), e.what());
      return 3;
    }
  }
  return 2;
}
