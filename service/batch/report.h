#pragma once
/// What `motif bench` writes into its output directory (all from the run records of
/// service/batch/runner.h):
///   results.csv   one row per run (ResultColumns)
///   summary.md    the per-variant table (SummaryMarkdown), also printed on stdout, and the
///                 multi-start table when a variant has more than one start
///   variants.svg  time per variant (quantiles), success per variant, success against the number
///                 of starts
///   convergence.svg  cost against iteration for the first few requests, one line per variant
///   benchmark.log the OMPL benchmark log (service/batch/ompl_log.h)
#include "service/batch/variant.h"

#include <nlohmann/json.hpp>

#include <functional>

#include <string>
#include <vector>

namespace motif::batch {

/// Per variant, over all its runs (every request, every repeat).
struct VariantSummary {
  std::string variant;
  int runs = 0;
  int successes = 0;
  double success_fraction = 0.0;
  double median_time = 0.0, q1_time = 0.0, q3_time = 0.0;  ///< solver wall time, s (all runs)
  double median_cpu = 0.0;        ///< CPU time of the worker process, s (all runs)
  double median_cost = 0.0;       ///< final total cost over runs with a finite cost (NaN: none)
  double best_fraction = 0.0;     ///< runs that succeeded within 1e-3 (relative) + 1e-6 of the
                                  ///< request's best successful cost over all variants
  int starts = 1;
  std::vector<double> success_at_starts;  ///< [k−1]: fraction of runs with a success in the first k starts
};

/// Quantile by linear interpolation between order statistics (p in [0, 1]); NaN for none.
double Quantile(std::vector<double> values, double p);

std::vector<VariantSummary> Summarise(const std::vector<nlohmann::json>& records, const std::vector<Variant>& variants);

/// The table: variant | runs | success | median time | IQR time | median cost | best cost found |
/// median CPU.
std::string SummaryMarkdown(const std::vector<VariantSummary>& summaries);
/// The multi-start table (empty when no variant has more than one start).
std::string MultiStartMarkdown(const std::vector<VariantSummary>& summaries);

/// Column names of results.csv: request, variant, repeat, status, success, cost_<term>… (total
/// first, then every term found in the records), min_clearance, clearance, joint_limit_margin,
/// iterations, evaluations, gradient_evaluations, wall_time_s, worker_time_s, cpu_time_s, starts,
/// best_start, check, message.
std::vector<std::string> ResultColumns(const std::vector<nlohmann::json>& records);
void WriteResultsCsv(const std::vector<nlohmann::json>& records, const std::string& path);

/// A scalar as a table cell: booleans 1/0, integers in full, numbers with `digits` significant
/// digits ("" when not finite); `text` for strings; "" otherwise (results.csv, the OMPL log).
std::string ScalarText(const nlohmann::json& v, int digits, const std::function<std::string(const std::string&)>& text);

void WriteVariantPlot(const std::vector<nlohmann::json>& records, const std::vector<VariantSummary>& summaries,
                      const std::string& path);
void WriteConvergencePlot(const std::vector<nlohmann::json>& records, const std::vector<Variant>& variants,
                          int max_requests, const std::string& path);

}  // namespace motif::batch
