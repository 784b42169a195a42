#pragma once
/// The OMPL benchmark log (the text format of ompl::tools::Benchmark::saveResultsToFile), so
/// that Debian's `ompl_benchmark_statistics` (package ompl-demos) reads a motif benchmark into
/// the SQLite database that Planner Arena shows:
///
///     ompl_benchmark_statistics DIR/benchmark.log -d benchmark.db
///
/// Mapping: the request set is one experiment; every variant is a planner (its spec, backend,
/// gradient, starts and options as the planner's common properties); every run (request ×
/// repeat) is a run of that planner, with the properties
///   time REAL (solver wall time, s), solved BOOLEAN (re-checked success), status ENUM
///   (converged | iteration limit | time limit | failed | invalid input), best cost REAL (final
///   total), every cost term as "cost <term> REAL", iterations, evaluations, gradient
///   evaluations INTEGER, min clearance, joint limit margin REAL, request VARCHAR(256),
///   request index, repeat, starts INTEGER, worker time, cpu time REAL;
/// and, per run, the progress properties time REAL and best cost REAL, one sample per entry of
/// the cost history. Only the total wall time of a solve is measured, so sample k of n is
/// placed at time wall·(k+1)/n (iterations taken as equally long).
#include "service/batch/variant.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace motif::batch {

struct OmplExperiment {
  std::string name;                  ///< one token (blanks become '_')
  std::string setup;                 ///< free text (requests, command line)
  double time_limit_s = 0.0;         ///< per run
  double total_time_s = 0.0;         ///< wall time of the whole benchmark
  int repeat = 1;
  long long seed = 0;
  std::string start_date;            ///< e.g. "2026-12-16 20:30:00"
};

void WriteOmplLog(const std::vector<nlohmann::json>& records, const std::vector<Variant>& variants,
                  const std::vector<std::string>& requests, const OmplExperiment& experiment, const std::string& path);

}  // namespace motif::batch
