#include "service/batch/report.h"

#include "model/error.h"
#include "service/plot/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <set>

namespace motif::batch {
namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Num(const json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN;
}

double Total(const json& rec) {
  return rec.contains("cost") && rec["cost"].is_object() ? Num(rec["cost"], "total") : kNaN;
}

std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c == '\n' || c == '\r' ? ' ' : c;
  }
  return out + "\"";
}

std::string Cell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean() || v.is_number() || v.is_string()) return ScalarText(v, 10, Csv);
  return Csv(v.dump());
}

std::string Seconds(double s) {
  char buf[32];
  if (!std::isfinite(s)) return "–";
  if (s < 10) std::snprintf(buf, sizeof buf, "%.3f", s);
  else std::snprintf(buf, sizeof buf, "%.1f", s);
  return buf;
}

std::string Percent(double f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f %%", 100.0 * f);
  return buf;
}

}  // namespace

double Quantile(std::vector<double> v, double p) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double h = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::vector<VariantSummary> Summarise(const std::vector<json>& records, const std::vector<Variant>& variants) {
  // Best successful cost per request, over every variant and repeat.
  std::map<std::string, double> best;
  for (const json& r : records)
    if (r.value("success", false) && std::isfinite(Total(r))) {
      const std::string req = r.value("request", "");
      best[req] = best.count(req) ? std::min(best[req], Total(r)) : Total(r);
    }
  std::vector<VariantSummary> out;
  for (const Variant& v : variants) {
    VariantSummary s;
    s.variant = v.name;
    s.starts = v.starts;
    std::vector<double> times, costs, cpu;
    std::vector<int> success_at(static_cast<std::size_t>(v.starts), 0);
    int best_count = 0;
    for (const json& r : records) {
      if (r.value("variant", "") != v.name) continue;
      ++s.runs;
      const bool ok = r.value("success", false);
      s.successes += ok;
      times.push_back(Num(r, "wall_time_s"));
      cpu.push_back(Num(r, "cpu_time_s"));
      costs.push_back(Total(r));
      const std::string req = r.value("request", "");
      if (ok && best.count(req) && Total(r) <= best[req] * (1 + 1e-3) + 1e-6) ++best_count;
      bool any = false;
      const json starts = r.contains("starts") ? r["starts"] : json::array();
      for (int k = 0; k < v.starts; ++k) {
        if (k < static_cast<int>(starts.size())) any = any || starts[k].value("success", false);
        success_at[static_cast<std::size_t>(k)] += any;
      }
    }
    if (s.runs > 0) {
      s.success_fraction = static_cast<double>(s.successes) / s.runs;
      s.best_fraction = static_cast<double>(best_count) / s.runs;
      for (int k : success_at) s.success_at_starts.push_back(static_cast<double>(k) / s.runs);
    }
    s.median_time = Quantile(times, 0.5);
    s.q1_time = Quantile(times, 0.25);
    s.q3_time = Quantile(times, 0.75);
    s.median_cost = Quantile(costs, 0.5);
    s.median_cpu = Quantile(cpu, 0.5);
    out.push_back(std::move(s));
  }
  return out;
}

std::string SummaryMarkdown(const std::vector<VariantSummary>& summaries) {
  std::string md =
      "| variant | runs | success | median time (s) | IQR time (s) | median cost | best cost found | median CPU (s) |\n"
      "|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const VariantSummary& s : summaries) {
    char cost[32];
    if (std::isfinite(s.median_cost)) std::snprintf(cost, sizeof cost, "%.4g", s.median_cost);
    else std::snprintf(cost, sizeof cost, "–");
    md += "| " + s.variant + " | " + std::to_string(s.runs) + " | " + Percent(s.success_fraction) + " (" +
          std::to_string(s.successes) + ") | " + Seconds(s.median_time) + " | " + Seconds(s.q1_time) + " – " +
          Seconds(s.q3_time) + " | " + cost + " | " + Percent(s.best_fraction) + " | " + Seconds(s.median_cpu) + " |\n";
  }
  return md;
}

std::string MultiStartMarkdown(const std::vector<VariantSummary>& summaries) {
  int most = 1;
  for (const auto& s : summaries) most = std::max(most, s.starts);
  if (most == 1) return "";
  std::string md = "| variant |";
  std::string rule = "|---|";
  for (int k = 1; k <= most; ++k) {
    md += " " + std::to_string(k) + (k == 1 ? " start |" : " starts |");
    rule += "---:|";
  }
  md += "\n" + rule + "\n";
  for (const auto& s : summaries) {
    if (s.starts == 1) continue;
    md += "| " + s.variant + " |";
    for (int k = 1; k <= most; ++k) {
      md += ' ';
      if (k <= s.starts) md += Percent(s.success_at_starts[static_cast<std::size_t>(k - 1)]);
      md += " |";
    }
    md += "\n";
  }
  return md;
}

std::vector<std::string> ResultColumns(const std::vector<json>& records) {
  static const std::vector<std::string> known{"total", "imitation", "collision", "joint_limits", "final_target",
                                              "smoothness"};
  std::set<std::string> found;
  for (const json& r : records)
    if (r.contains("cost") && r["cost"].is_object())
      for (auto it = r["cost"].begin(); it != r["cost"].end(); ++it) found.insert(it.key());
  std::vector<std::string> cols{"request", "variant", "repeat", "status", "success"};
  for (const auto& k : known) cols.push_back("cost_" + k);
  for (const auto& k : found)
    if (std::find(known.begin(), known.end(), k) == known.end()) cols.push_back("cost_" + k);
  for (const char* c : {"min_clearance", "clearance", "joint_limit_margin", "iterations", "evaluations",
                        "gradient_evaluations", "wall_time_s", "worker_time_s", "cpu_time_s", "starts", "best_start", "check",
                        "message"})
    cols.push_back(c);
  return cols;
}

std::string ScalarText(const json& v, int digits, const std::function<std::string(const std::string&)>& text) {
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) {
    const double x = v.get<double>();
    if (!std::isfinite(x)) return "";
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    return buf;
  }
  if (v.is_string()) return text(v.get<std::string>());
  return "";
}

void WriteResultsCsv(const std::vector<json>& records, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError("--out: cannot write '" + path + "'");
  const auto cols = ResultColumns(records);
  for (std::size_t i = 0; i < cols.size(); ++i) out << (i ? "," : "") << cols[i];
  out << "\n";
  for (const json& r : records) {
    for (std::size_t i = 0; i < cols.size(); ++i) {
      const std::string& c = cols[i];
      json v;
      if (c.rfind("cost_", 0) == 0) {
        const std::string term = c.substr(5);
        if (r.contains("cost") && r["cost"].is_object() && r["cost"].contains(term)) v = r["cost"][term];
      } else if (c == "starts") {
        v = r.contains("starts") ? json(r["starts"].size()) : json(nullptr);
      } else if (r.contains(c)) {
        v = r[c];
      }
      out << (i ? "," : "") << Cell(v);
    }
    out << "\n";
  }
}

void WriteVariantPlot(const std::vector<json>& records, const std::vector<VariantSummary>& summaries,
                      const std::string& path) {
  plot::Figure fig;
  fig.title = "motif bench: solver variants";
  fig.columns = 3;
  fig.panel_width = 460;
  // All three panels first: a reference taken before a later emplace_back would dangle once
  // the vector reallocates (AddressSanitizer found it: heap-use-after-free).
  fig.panels.resize(3);
  plot::Panel& time = fig.panels[0];
  time.title = "solver wall time per run (sorted)";
  time.x_label = "fraction of runs";
  time.y_label = "s";
  time.log_y = true;
  plot::Panel& success = fig.panels[1];
  success.title = "success per variant (bar), best cost found (dot)";
  success.x_label = "variant (legend order)";
  success.y_label = "fraction of runs";
  success.y_range = std::make_pair(0.0, 1.0);
  plot::Panel& starts = fig.panels[2];
  starts.title = "success against number of starts";
  starts.x_label = "starts";
  starts.y_label = "fraction of runs";
  starts.y_range = std::make_pair(0.0, 1.0);
  const auto& palette = plot::Palette();
  for (std::size_t i = 0; i < summaries.size(); ++i) {
    const VariantSummary& s = summaries[i];
    const std::string colour = palette[i % palette.size()];
    std::vector<double> t;
    for (const json& r : records)
      if (r.value("variant", "") == s.variant && r.contains("wall_time_s") && r["wall_time_s"].is_number())
        t.push_back(std::max(1e-4, r["wall_time_s"].get<double>()));
    std::sort(t.begin(), t.end());
    plot::Line& lt = time.lines.emplace_back();
    for (std::size_t k = 0; k < t.size(); ++k) {
      lt.x.push_back(t.size() == 1 ? 0.5 : static_cast<double>(k) / static_cast<double>(t.size() - 1));
      lt.y.push_back(t[k]);
    }
    lt.color = colour;
    lt.label = s.variant;
    plot::Line& bar = success.lines.emplace_back();
    bar.x = {static_cast<double>(i), static_cast<double>(i)};
    bar.y = {0.0, s.success_fraction};
    bar.color = colour;
    bar.width = 14;
    bar.label = s.variant;
    plot::Line& dot = success.lines.emplace_back();
    dot.x = {static_cast<double>(i)};
    dot.y = {s.best_fraction};
    dot.color = "black";
    dot.width = 0;
    dot.markers = true;
    dot.marker_radius = 3.5;
    plot::Line& ls = starts.lines.emplace_back();
    for (std::size_t k = 0; k < s.success_at_starts.size(); ++k) {
      ls.x.push_back(static_cast<double>(k + 1));
      ls.y.push_back(s.success_at_starts[k]);
    }
    ls.color = colour;
    ls.markers = true;
    ls.label = s.variant;
  }
  success.x_range = std::make_pair(-0.7, static_cast<double>(summaries.size()) - 0.3);
  plot::WriteSvg(fig, path);
}

void WriteConvergencePlot(const std::vector<json>& records, const std::vector<Variant>& variants, int max_requests,
                          const std::string& path) {
  std::vector<std::string> requests;
  for (const json& r : records) {
    const std::string name = r.value("request", "");
    if (std::find(requests.begin(), requests.end(), name) == requests.end() &&
        static_cast<int>(requests.size()) < max_requests)
      requests.push_back(name);
  }
  plot::Figure fig;
  fig.title = "cost against iteration (repeat 0; NLopt: per improving evaluation)";
  fig.columns = std::min<int>(2, std::max<int>(1, static_cast<int>(requests.size())));
  fig.panel_width = 520;
  const auto& palette = plot::Palette();
  for (const std::string& req : requests) {
    plot::Panel& p = fig.panels.emplace_back();
    p.title = req;
    p.x_label = "iteration";
    p.y_label = "total cost";
    p.log_y = true;
    for (std::size_t v = 0; v < variants.size(); ++v)
      for (const json& r : records) {
        if (r.value("request", "") != req || r.value("variant", "") != variants[v].name || r.value("repeat", 0) != 0)
          continue;
        plot::Line& l = p.lines.emplace_back();
        l.color = palette[v % palette.size()];
        l.label = variants[v].name;
        if (r.contains("history") && r["history"].is_array())
          for (std::size_t k = 0; k < r["history"].size(); ++k) {
            l.x.push_back(static_cast<double>(k));
            l.y.push_back(r["history"][k].is_number() ? r["history"][k].get<double>() : kNaN);
          }
      }
  }
  plot::WriteSvg(fig, path);
}

}  // namespace motif::batch
