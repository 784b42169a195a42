#pragma once
/// Sub-command registry of the `motif` executable.
///
/// Each sub-command lives in its own file in service/cli/ and registers itself with
/// MOTIF_COMMAND(name, description, setup). `setup` receives the CLI11 sub-app, adds its
/// options and returns the function that runs the command and yields the exit status.
/// Exceptions escaping a command are reported by main(): motif::InputError → status 2.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace motif::cli {

using Runner = std::function<int()>;
using Setup = std::function<Runner(CLI::App&)>;

struct Command {
  std::string name;
  std::string description;
  Setup setup;
};

std::vector<Command>& Registry();

struct Registrar {
  Registrar(std::string name, std::string description, Setup setup) {
    Registry().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

}  // namespace motif::cli

#define MOTIF_CLI_CAT2(a, b) a##b
#define MOTIF_CLI_CAT(a, b) MOTIF_CLI_CAT2(a, b)
#define MOTIF_COMMAND(name, description, setup) \
  static ::motif::cli::Registrar MOTIF_CLI_CAT(motif_command_registrar_, __LINE__)(name, description, setup)
