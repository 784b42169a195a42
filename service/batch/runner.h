#pragma once
/// Running benchmark runs: one run = one request solved by one variant (once per repeat).
///
/// Ipopt 3.11.9 + MUMPS is not re-entrant, so runs never share a process: RunPool forks one
/// worker process per run (at most `jobs` alive at once). The worker solves, writes its record
/// (JSON) to a pipe and exits; the parent never solves. A worker that dies (signal, exit
/// without a record) or outlives its watchdog is killed and its run recorded with status
/// "failed" and a message saying what happened. Every run gets exactly one record, whatever
/// `jobs` is, and the records do not depend on it (only the measured times do).
///
/// Record (JSON object), as results.csv has it:
///   "request", "variant", "repeat", "status" (a SolveStatusName, or "failed" for a lost worker),
///   "message", "cost": {"total", <every cost term>}, "min_clearance" (null: no clearance pairs),
///   "clearance" (required), "joint_limit_margin", "iterations", "evaluations",
///   "gradient_evaluations" (summed over starts), "wall_time_s" (solver wall time, summed over
///   starts), "worker_time_s" (the worker's whole run: build + solve + checks), "cpu_time_s"
///   (CPU time, user + system, of the worker process, from wait4: what a loaded machine
///   distorts least),
///   "success" (re-checked: status converged, min clearance ≥ required along the whole
///   trajectory, every joint inside its limits at every state, all values finite),
///   "check" ("ok" or what failed), "history" (cost per iteration of the kept start),
///   "starts": [{"status", "total", "success"}] per start, "best_start".
#include "service/batch/variant.h"

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace motif::batch {

/// Solves `request` with `variant` (all starts) in this process and returns the record.
/// Solver trouble is a status; an InputError while building gives status "invalid input".
nlohmann::json RunOne(const MovementRequest& request, const Variant& variant, int repeat, double time_limit);

/// Fills `record` from the solves of one run, (result JSON of SolveRequest, CheckResult) per
/// start: the kept start is the first successful one with the lowest cost, else the lowest cost;
/// counts and times are summed over the starts.
void FillRecord(nlohmann::json& record, std::vector<std::pair<nlohmann::json, std::string>> solves);

/// Re-checks a `motif solve` result against its session: returns "ok" or what failed.
std::string CheckResult(MovementSession& session, const nlohmann::json& result);

/// The record of a run that produced none (worker died or was killed).
nlohmann::json LostRecord(const std::string& request, const std::string& variant, int repeat,
                          const std::string& message);

struct PoolOptions {
  int jobs = 1;
  /// Watchdog per run (seconds): a worker still running after this is killed.
  std::function<double(std::size_t run)> watchdog_s;
  /// Called in the parent after every finished run, in completion order.
  std::function<void(std::size_t run, const nlohmann::json& record)> on_done;
  /// Called in the parent about every 200 ms (for a progress display).
  std::function<void()> on_tick;
};

/// Runs `count` runs, `run(i)` in a forked worker process for each i, at most `jobs` at once.
/// Returns the records by run index. `lost(i, message)` builds the record of a lost worker.
std::vector<nlohmann::json> RunPool(std::size_t count, const std::function<nlohmann::json(std::size_t)>& run,
                                    const std::function<nlohmann::json(std::size_t, const std::string&)>& lost,
                                    const PoolOptions& options);

}  // namespace motif::batch
