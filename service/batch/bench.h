#pragma once
/// `motif bench`: every request with every solver variant, `repeat` times, in worker processes
/// (runner.h), then the outputs of report.h and ompl_log.h in `out`.
#include <string>
#include <vector>

namespace motif::batch {

struct BenchOptions {
  std::vector<std::string> requests;   ///< files or directories
  std::vector<std::string> solvers;    ///< variant specs / names / "all"
  std::string variants_file;           ///< empty: DefaultVariantFile()
  int repeat = 1;
  int jobs = 1;
  bool via_dds = false;
  int domain = 0;
  double time_limit = 0.0;             ///< > 0: replaces every request's solver time limit
  std::string out;
  int plot_requests = 4;
  bool resume = false;                 ///< keep the rows of out/runs.partial.jsonl, run only the rest
  bool progress = true;                ///< a progress bar on stderr when it is a terminal
};

/// The request files named by `items` (directories: their *.json but *.primitive.json and
/// generation.json, sorted). Throws InputError for a missing path or an empty set.
std::vector<std::string> RequestFiles(const std::vector<std::string>& items);

/// Runs the benchmark and writes the outputs; prints the summary on stdout. Returns the exit
/// status (0: every run has its row). Throws InputError for bad input (before any run).
int RunBenchmark(const BenchOptions& options);

}  // namespace motif::batch
