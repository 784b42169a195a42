// motif bench: every request with every solver variant, in worker processes; results.csv,
// summary.md (and on stdout), plots and an OMPL benchmark log (service/batch/*.h).
#include "model/error.h"
#include "service/batch/bench.h"
#include "service/cli/command.h"
#include "service/cli/util.h"

#include <cstdio>

namespace motif::cli {
namespace {

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<batch::BenchOptions>();
  auto solvers = std::make_shared<std::string>("all");
  app.add_option("--requests", o->requests,
                 "request files, or directories of them (every *.json but *.primitive.json and generation.json)")
      ->required()
      ->expected(1, -1);
  app.add_option("--solvers", *solvers,
                 "comma-separated variants: BACKEND[/fd|/adjoint|/starts=N|/iterations=N|/spread=F|/OPTION=VALUE]..., "
                 "names from the variants file, or all (every backend, then every named variant)")
      ->capture_default_str();
  app.add_option("--variants", o->variants_file, "variants file (default: service/batch/variants.json)");
  app.add_option("--repeat", o->repeat, "runs of every request with every variant")->capture_default_str();
  app.add_option("--jobs", o->jobs, "worker processes solving at once (one solve per process)")->capture_default_str();
  app.add_flag("--via-dds", o->via_dds, "send the runs to motif serve workers over DDS (CYCLONEDDS_URI configures DDS; --jobs runs in flight)");
  app.add_option("--domain", o->domain, "DDS domain id for --via-dds")->capture_default_str();
  app.add_option("--time-limit", o->time_limit, "solver time limit per start, s (default: the request's)");
  app.add_option("--out", o->out, "output directory (created)")->required();
  app.add_flag("--resume", o->resume,
               "go on with an interrupted benchmark of the same requests and variants: keep the rows of "
               "--out/runs.partial.jsonl and run only the rest");
  app.add_option("--plot-requests", o->plot_requests, "requests shown in convergence.svg")->capture_default_str();
  app.footer(
      "Writes results.csv, summary.md, variants.svg, convergence.svg, benchmark.log (OMPL benchmark log for\n"
      "ompl_benchmark_statistics) and runs.jsonl into --out. Exit status 0 when every run has a row (failed runs\n"
      "included), 2 for bad input. While it runs, every finished row is appended to runs.partial.jsonl\n"
      "(completion order; removed when the outputs are written), so `wc -l` shows how far it got.");
  return [o, solvers] {
    o->solvers = SplitList(*solvers);
    return batch::RunBenchmark(*o);
  };
}

MOTIF_COMMAND("bench", "benchmark solver variants on many requests (worker processes, CSV, plots, OMPL log)", Setup);

}  // namespace
}  // namespace motif::cli
