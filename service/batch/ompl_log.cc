#include "service/batch/ompl_log.h"

#include "model/error.h"
#include "service/batch/report.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

namespace motif::batch {
namespace {

using nlohmann::json;

const std::vector<std::string>& StatusNames() {
  static const std::vector<std::string> names{"converged", "iteration limit", "time limit", "failed", "invalid input"};
  return names;
}

// One value of a run line: numbers in full precision, empty for missing or non-finite.
std::string Value(const json& v) {
  return ScalarText(v, 12, [](std::string s) {
    std::replace(s.begin(), s.end(), ';', ',');
    std::replace(s.begin(), s.end(), '\n', ' ');
    return s;
  });
}

std::string OneToken(std::string s) {
  for (char& c : s)
    if (c == ' ' || c == '\t' || c == '\n') c = '_';
  return s.empty() ? "motif" : s;
}

std::string OneLine(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

}  // namespace

void WriteOmplLog(const std::vector<json>& records, const std::vector<Variant>& variants,
                  const std::vector<std::string>& requests, const OmplExperiment& e, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError("--out: cannot write '" + path + "'");
  char host[256] = "localhost";
  gethostname(host, sizeof host - 1);
  std::vector<std::string> terms;
  for (const std::string& c : ResultColumns(records))
    if (c.rfind("cost_", 0) == 0 && c != "cost_total") terms.push_back(c.substr(5));

  out << "motif version " << MOTIF_VERSION << "\n";
  out << "Experiment " << OneToken(e.name) << "\n";
  out << "2 experiment properties\n";
  out << "requests INTEGER = " << requests.size() << "\n";
  out << "repeat INTEGER = " << e.repeat << "\n";
  out << "Running on " << OneToken(host) << "\n";
  out << "Starting at " << e.start_date << "\n";
  out << "<<<|\n" << e.setup << (e.setup.empty() || e.setup.back() == '\n' ? "" : "\n") << "|>>>\n";
  out << "<<<|\n|>>>\n";
  out << e.seed << " is the random seed\n";
  out << Value(json(e.time_limit_s)) << " seconds per run\n";
  out << "0 MB per run\n";
  out << requests.size() * static_cast<std::size_t>(e.repeat) << " runs per planner\n";
  out << Value(json(e.total_time_s)) << " seconds spent to collect the data\n";
  out << "1 enum types\n";
  out << "status";
  for (const auto& s : StatusNames()) out << "|" << s;
  out << "\n";
  out << variants.size() << " planners\n";
  for (const Variant& v : variants) {
    out << OneToken(v.name) << "\n";
    std::vector<std::string> common{"spec VARCHAR(256) = " + OneLine(v.spec), "backend VARCHAR(64) = " + v.backend,
                                    std::string("gradient VARCHAR(64) = ") +
                                        (v.gradient ? opt::GradientModeName(*v.gradient) : "request"),
                                    "starts INTEGER = " + std::to_string(v.starts)};
    if (v.max_iterations) common.push_back("max_iterations INTEGER = " + std::to_string(*v.max_iterations));
    for (const auto& [k, value] : v.options) common.push_back("option_" + OneToken(k) + " VARCHAR(256) = " + OneLine(value));
    out << common.size() << " common properties\n";
    for (const auto& c : common) out << c << "\n";

    std::vector<std::string> props{"time REAL", "solved BOOLEAN", "status ENUM", "best cost REAL"};
    for (const auto& t : terms) props.push_back("cost " + t + " REAL");
    for (const char* p : {"iterations INTEGER", "evaluations INTEGER", "gradient evaluations INTEGER",
                          "min clearance REAL", "joint limit margin REAL", "request VARCHAR(256)",
                          "request index INTEGER", "repeat INTEGER", "starts INTEGER", "worker time REAL",
                          "cpu time REAL"})
      props.push_back(p);
    out << props.size() << " properties for each run\n";
    for (const auto& p : props) out << p << "\n";

    std::vector<const json*> runs;
    for (const json& r : records)
      if (r.value("variant", "") == v.name) runs.push_back(&r);
    out << runs.size() << " runs\n";
    for (const json* rp : runs) {
      const json& r = *rp;
      const json cost = r.contains("cost") && r["cost"].is_object() ? r["cost"] : json::object();
      const auto st = std::find(StatusNames().begin(), StatusNames().end(), r.value("status", "failed"));
      const auto ri = std::find(requests.begin(), requests.end(), r.value("request", ""));
      std::vector<json> vals{r.value("wall_time_s", json()), r.value("success", false),
                             static_cast<long long>(st - StatusNames().begin()), cost.value("total", json())};
      for (const auto& t : terms) vals.push_back(cost.value(t, json()));
      vals.push_back(r.value("iterations", json()));
      vals.push_back(r.value("evaluations", json()));
      vals.push_back(r.value("gradient_evaluations", json()));
      vals.push_back(r.value("min_clearance", json()));
      vals.push_back(r.value("joint_limit_margin", json()));
      vals.push_back(r.value("request", ""));
      vals.push_back(static_cast<long long>(ri - requests.begin()));
      vals.push_back(r.value("repeat", 0));
      vals.push_back(r.contains("starts") ? json(r["starts"].size()) : json());
      vals.push_back(r.value("worker_time_s", json()));
      vals.push_back(r.value("cpu_time_s", json()));
      for (const json& x : vals) out << Value(x) << "; ";
      out << "\n";
    }
    out << "2 progress properties for each run\n";
    out << "time REAL\n";
    out << "best cost REAL\n";
    out << runs.size() << " runs\n";
    for (const json* rp : runs) {
      const json& r = *rp;
      const double wall = r.contains("wall_time_s") && r["wall_time_s"].is_number() ? r["wall_time_s"].get<double>() : 0.0;
      if (r.contains("history") && r["history"].is_array()) {
        const std::size_t n = r["history"].size();
        double best = INFINITY;
        for (std::size_t k = 0; k < n; ++k) {
          const json& h = r["history"][k];
          if (h.is_number()) best = std::min(best, h.get<double>());
          out << Value(json(wall * static_cast<double>(k + 1) / static_cast<double>(n))) << ","
              << (std::isfinite(best) ? Value(json(best)) : "") << ",;";
        }
      }
      out << "\n";
    }
    out << ".\n";
  }
}

}  // namespace motif::batch
