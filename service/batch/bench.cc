#include "service/batch/bench.h"

#include "model/error.h"
#include "model/safe_io.h"
#include "service/batch/ompl_log.h"
#include "service/batch/remote.h"
#include "service/batch/report.h"
#include "service/batch/runner.h"
#include "service/batch/variant.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>

namespace motif::batch {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string Clock2(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

// done/total, elapsed and an estimate of the rest, redrawn in place; only on a terminal.
class Progress {
 public:
  Progress(std::size_t total, bool enabled) : total_(total), enabled_(enabled && isatty(STDERR_FILENO)) {}
  void Done(bool failed) {
    ++done_;
    failed_ += failed;
    Draw();
  }
  void Draw() {
    if (!enabled_) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const double rest = done_ ? elapsed / static_cast<double>(done_) * static_cast<double>(total_ - done_) : NAN;
    const int width = 30;
    const int fill = total_ ? static_cast<int>(width * done_ / total_) : width;
    std::string bar(static_cast<std::size_t>(fill), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r[%s] %zu/%zu  elapsed %s  remaining ~%s  failed %zu ", bar.c_str(), done_, total_,
                 Clock2(elapsed).c_str(), Clock2(rest).c_str(), failed_);
    std::fflush(stderr);
  }
  void Finish() {
    if (enabled_) std::fprintf(stderr, "\n");
  }

 private:
  std::size_t total_, done_ = 0, failed_ = 0;
  bool enabled_;
  Clock::time_point start_ = Clock::now();
};

std::string Now() {
  const std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
  return buf;
}

void WriteText(const std::string& text, const std::string& path) { WriteFileAtomic(path, text, "--out"); }

}  // namespace

std::vector<std::string> RequestFiles(const std::vector<std::string>& items) {
  std::vector<std::string> files;
  for (const std::string& item : items) {
    std::error_code ec;
    if (fs::is_directory(item, ec)) {
      std::vector<std::string> here;
      for (const auto& e : fs::directory_iterator(item)) {
        const std::string name = e.path().filename().string();
        if (e.path().extension() == ".json" && name.find(".primitive.") == std::string::npos &&
            name != "generation.json")
          here.push_back(e.path().string());
      }
      std::sort(here.begin(), here.end());
      if (here.empty()) throw InputError("--requests: directory '" + item + "' holds no request (*.json)");
      files.insert(files.end(), here.begin(), here.end());
    } else if (fs::is_regular_file(item, ec)) {
      files.push_back(item);
    } else {
      throw InputError("--requests: '" + item + "' is neither a request file nor a directory");
    }
  }
  if (files.empty()) throw InputError("--requests: expected at least one request file or directory");
  return files;
}

int RunBenchmark(const BenchOptions& o) {
  if (o.repeat < 1 || o.repeat > 10000) throw InputError("--repeat: expected 1 … 10000, got " + std::to_string(o.repeat));
  if (o.jobs < 1 || o.jobs > 256) throw InputError("--jobs: expected 1 … 256, got " + std::to_string(o.jobs));
  if (!(o.time_limit >= 0) || !std::isfinite(o.time_limit))
    throw InputError("--time-limit: expected a number of seconds >= 0");
  if (o.out.empty()) throw InputError("--out: required");

  const auto named = LoadVariantFile(o.variants_file.empty() ? DefaultVariantFile() : o.variants_file);
  const std::vector<Variant> variants = ExpandVariants(o.solvers, named);
  if (o.via_dds)
    for (const Variant& v : variants)
      if (v.starts > 1)
        throw InputError("--via-dds: variant '" + v.name + "' has " + std::to_string(v.starts) +
                         " starts; the service solves from the primitive mean only (run multi-start locally)");
  const std::vector<std::string> files = RequestFiles(o.requests);
  std::vector<MovementRequest> requests;
  std::vector<std::string> names;
  for (const std::string& f : files) {
    requests.push_back(LoadRequest(f));
    if (std::find(names.begin(), names.end(), requests.back().name) != names.end())
      throw InputError("--requests: two requests are named '" + requests.back().name + "' (" + f + ")");
    names.push_back(requests.back().name);
  }
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw InputError("--out: cannot create directory '" + o.out + "': " + ec.message());

  struct Run {
    std::size_t request, variant;
    int repeat;
  };
  std::vector<Run> runs;
  for (std::size_t r = 0; r < requests.size(); ++r)
    for (std::size_t v = 0; v < variants.size(); ++v)
      for (int k = 0; k < o.repeat; ++k) runs.push_back({r, v, k});

  // Rows are appended to runs.partial.jsonl as they finish (completion order), so a long run
  // shows how far it got and a killed one can go on with --resume; its first line names the
  // benchmark, and a resume of another benchmark is refused.
  const fs::path out(o.out);
  const fs::path partial = out / "runs.partial.jsonl";
  json header{{"motif_bench", {{"requests", names},
                               {"variants", [&] {
                                  json v = json::array();
                                  for (const Variant& x : variants) v.push_back(x.name);
                                  return v;
                                }()},
                               {"repeat", o.repeat},
                               {"time_limit", o.time_limit},
                               {"via_dds", o.via_dds}}}};
  std::vector<json> records(runs.size());
  std::vector<bool> have(runs.size(), false);
  std::size_t resumed = 0;
  if (o.resume && fs::exists(partial)) {
    std::ifstream in(partial);
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
      json rec = json::parse(line, nullptr, /*allow_exceptions=*/false);
      if (first) {
        first = false;
        if (rec != header)
          throw InputError("--resume: " + partial.string() +
                           " belongs to another benchmark (requests, variants, repeat, time limit or --via-dds "
                           "differ); expected " + header.dump());
        continue;
      }
      if (rec.is_discarded() || !rec.is_object()) continue;  // a line cut short when the run was killed
      const auto name = std::find(names.begin(), names.end(), rec.value("request", std::string()));
      for (std::size_t i = 0; i < runs.size() && name != names.end(); ++i)
        if (!have[i] && runs[i].request == std::size_t(name - names.begin()) &&
            variants[runs[i].variant].name == rec.value("variant", std::string()) &&
            runs[i].repeat == rec.value("repeat", -1)) {
          records[i] = rec;
          have[i] = true;
          ++resumed;
          break;
        }
    }
  }
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (!have[i]) todo.push_back(i);
  std::ofstream rows;
  {
    // Rewritten from what is kept: a resumed file loses its cut-short lines and duplicates.
    rows.open(partial, std::ios::trunc);
    rows << header.dump() << "\n";
    for (std::size_t i = 0; i < runs.size(); ++i)
      if (have[i]) rows << records[i].dump() << "\n";
    rows.flush();
    if (!rows) throw InputError("--out: cannot write '" + partial.string() + "'");
  }

  const std::string start_date = Now();
  const auto t0 = Clock::now();
  Progress progress(todo.size(), o.progress);
  PoolOptions pool;
  pool.jobs = o.jobs;
  pool.watchdog_s = [&](std::size_t k) {
    const Run& run = runs[todo[k]];
    double limit = o.time_limit > 0 ? o.time_limit : requests[run.request].solver.time_limit;
    if (limit <= 0) limit = 600;
    return 2.0 * limit * variants[run.variant].starts + 60.0;
  };
  pool.on_done = [&](std::size_t, const json& rec) {
    rows << rec.dump() << "\n";
    rows.flush();
    progress.Done(!rec.value("success", false));
  };
  pool.on_tick = [&] { progress.Draw(); };
  std::vector<json> fresh;
  if (o.via_dds) {
    std::vector<RemoteRun> remote;
    for (std::size_t k = 0; k < todo.size(); ++k) {
      const Run& run = runs[todo[k]];
      remote.push_back({ApplyVariant(requests[run.request], variants[run.variant], o.time_limit),
                        variants[run.variant].name, run.repeat, pool.watchdog_s(k)});
    }
    fresh = RunRemote(remote, o.domain, o.jobs, 30.0, pool);
  } else {
    fresh = RunPool(
        todo.size(),
        [&](std::size_t k) {
          const Run& run = runs[todo[k]];
          return RunOne(requests[run.request], variants[run.variant], run.repeat, o.time_limit);
        },
        [&](std::size_t k, const std::string& message) {
          const Run& run = runs[todo[k]];
          return LostRecord(names[run.request], variants[run.variant].name, run.repeat, message);
        },
        pool);
  }
  for (std::size_t k = 0; k < todo.size(); ++k) records[todo[k]] = std::move(fresh[k]);
  rows.close();
  progress.Finish();
  const double total_time = std::chrono::duration<double>(Clock::now() - t0).count();

  WriteResultsCsv(records, (out / "results.csv").string());
  {
    std::string jl;
    for (const json& r : records) jl += r.dump() + "\n";
    WriteText(jl, (out / "runs.jsonl").string());
  }
  fs::remove(partial, ec);
  const auto summaries = Summarise(records, variants);
  std::string md = "# motif bench\n\n";
  md += std::to_string(requests.size()) + " requests × " + std::to_string(variants.size()) + " variants × " +
        std::to_string(o.repeat) + " repeats = " + std::to_string(records.size()) + " runs, " +
        std::to_string(o.jobs) + " worker processes, " + Clock2(total_time) + " wall time, started " + start_date +
        (resumed ? " (resumed: " + std::to_string(resumed) + " runs from an earlier invocation, not in the wall time)"
                 : std::string()) +
        ".\n\n";
  md += "Success = converged and, re-checked on the trajectory, clearance ≥ the request's and every joint inside "
        "its limits. Times are solver wall times (all runs), CPU the worker process's user + system time; median cost over runs with a finite cost; best cost "
        "found = successful and within 1e-3 (relative) of the best successful cost of that request over all "
        "variants.\n\n";
  md += SummaryMarkdown(summaries);
  const std::string ms = MultiStartMarkdown(summaries);
  if (!ms.empty()) md += "\nMulti-start: success with the first k starts (the primitive mean first)\n\n" + ms;
  md += "\nVariants:\n\n";
  for (const Variant& v : variants)
    md += "- `" + v.name + "`: " + v.spec + (v.description.empty() ? "" : " — " + v.description) + "\n";
  WriteText(md, (out / "summary.md").string());
  WriteVariantPlot(records, summaries, (out / "variants.svg").string());
  WriteConvergencePlot(records, variants, o.plot_requests, (out / "convergence.svg").string());

  OmplExperiment e;
  e.name = fs::path(files.front()).parent_path().filename().string();
  if (e.name.empty()) e.name = "motif_bench";
  e.setup = "motif bench: " + std::to_string(requests.size()) + " requests\n";
  for (const auto& f : files) e.setup += f + "\n";
  e.time_limit_s = o.time_limit > 0 ? o.time_limit : requests.front().solver.time_limit;
  e.total_time_s = total_time;
  e.repeat = o.repeat;
  e.start_date = start_date;
  WriteOmplLog(records, variants, names, e, (out / "benchmark.log").string());

  std::printf("%s", SummaryMarkdown(summaries).c_str());
  if (!ms.empty()) std::printf("\nmulti-start: success with the first k starts\n%s", ms.c_str());
  std::printf("\n%zu runs in %s; results.csv, summary.md, variants.svg, convergence.svg, benchmark.log in %s\n",
              records.size(), Clock2(total_time).c_str(), o.out.c_str());
  return 0;
}

}  // namespace motif::batch
