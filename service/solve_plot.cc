#include "service/solve_plot.h"

#include "model/error.h"
#include "service/plot/svg_plot.h"

#include <cmath>
#include <limits>

namespace motif {
namespace {

std::vector<double> Column(const nlohmann::json& rows, std::size_t k) {
  std::vector<double> out;
  for (const auto& r : rows) out.push_back(r[k].get<double>());
  return out;
}

std::vector<double> Numbers(const nlohmann::json& list) {
  std::vector<double> out;
  for (const auto& v : list) out.push_back(v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN());
  return out;
}

}  // namespace

void WriteSolvePlot(const nlohmann::json& r, const std::string& path) {
  if (!r.contains("task_trajectory") || !r.contains("trajectory"))
    throw InputError("plot: the result has no trajectories (status " + r.value("status", "?") + ")");
  const auto& tt = r["task_trajectory"];
  const std::vector<double> t = Numbers(r["trajectory"]["t"]);
  plot::Figure fig;
  fig.title = r.value("name", "") + ": " + r.value("solver", "") + ", " + r.value("status", "") +
              " (cost " + std::to_string(r["initial_cost"]["total"].get<double>()) + " -> " +
              std::to_string(r["cost"]["total"].get<double>()) + ")";
  // Task components are in L2's task frame (solver/learning/task_space.h), as the primitive's.
  if (tt.contains("frame") && tt["frame"].is_string()) fig.title += "; task frame " + tt["frame"].get<std::string>();
  fig.columns = 3;
  const auto& comps = tt["components"];
  const auto& vias = r["viapoints"];
  for (std::size_t k = 0; k < comps.size(); ++k) {
    plot::Panel& p = fig.panels.emplace_back();
    const std::string name = comps[k].get<std::string>();
    p.title = "task component " + name;
    p.x_label = "time (s)";
    p.y_label = k < 3 ? "m (L1 in L2)" : "rad";
    const std::vector<double> mu = Column(tt["mean"], k), sd = Column(tt["std"], k);
    std::vector<double> lo(mu.size()), hi(mu.size());
    for (std::size_t i = 0; i < mu.size(); ++i) {
      lo[i] = mu[i] - 2 * sd[i];
      hi[i] = mu[i] + 2 * sd[i];
    }
    p.bands.push_back({t, lo, hi, "#9ecae1", 0.5, "demos mu +/- 2 sigma"});
    p.lines.push_back({t, mu, "#3182bd", 1.2, 1.0, "4 3", "mu", false, 2.5});
    p.lines.push_back({t, Column(tt["initial_x"], k), "#e6550d", 1.5, 0.9, "", "via-points at mu", false, 2.5});
    p.lines.push_back({t, Column(tt["x"], k), "#31a354", 2.0, 1.0, "", "optimised", false, 2.5});
    plot::Line v;
    v.x = Numbers(vias["times"]);
    v.y = Column(vias["values"], k);
    v.color = "#31a354";
    v.width = 0.0;
    v.markers = true;
    v.marker_radius = 4;
    v.label = "optimised via-points";
    p.lines.push_back(v);
  }
  {
    plot::Panel& p = fig.panels.emplace_back();
    p.title = "clearance to the obstacles";
    p.x_label = "time (s)";
    p.y_label = "m";
    p.lines.push_back({t, Numbers(r["clearance_trajectory"]["initial"]), "#e6550d", 1.5, 1.0, "", "via-points at mu",
                       false, 2.5});
    p.lines.push_back({t, Numbers(r["clearance_trajectory"]["optimised"]), "#31a354", 2.0, 1.0, "", "optimised",
                       false, 2.5});
    p.hlines.push_back(r.value("clearance", 0.0));
    p.hlines.push_back(0.0);
  }
  if (r.contains("history") && !r["history"].empty()) {
    plot::Panel& p = fig.panels.emplace_back();
    p.title = "cost per iteration";
    p.x_label = "iteration";
    p.y_label = "total cost";
    p.log_y = true;
    std::vector<double> it, c = Numbers(r["history"]);
    for (std::size_t i = 0; i < c.size(); ++i) it.push_back(static_cast<double>(i));
    p.lines.push_back({it, c, "#756bb1", 1.5, 1.0, "", "", false, 2.5});
  }
  plot::WriteSvg(fig, path);
}

}  // namespace motif
