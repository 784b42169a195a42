// motif execute: solve a movement request (or take an earlier result) and run it in the
// Bullet simulation in closed loop; the outcome is measured in physics (service/execute.h).
#include "model/error.h"
#include "model/json_input.h"
#include "service/cli/command.h"
#include "service/execute.h"
#include "service/movement_request.h"
#include "service/plot/svg_plot.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <unistd.h>

namespace motif::cli {
namespace {

struct ExecuteCliOptions {
  std::string request;
  std::string result;
  std::string record;
  std::string plot;
  std::string solver;
  std::string chart;
  bool mean = false;
  bool json = false;
};

// Regular files only, size-capped, depth and number limits (model/json_input.h).
nlohmann::json ReadJson(const std::string& path, const char* what) {
  return LoadJsonFile(path, std::string(what) + " file");
}

void WritePlot(const nlohmann::json& record, const std::string& path) {
  plot::Figure fig;
  fig.title = "motif execute: " + record.value("name", std::string());
  fig.columns = 2;
  fig.panels.resize(2);  // both first: a reference kept across an emplace_back would dangle
  plot::Panel& pc = fig.panels[0];
  pc.title = "clearance to the obstacles (Bullet)";
  pc.x_label = "t [s]";
  pc.y_label = "m";
  plot::Panel& pp = fig.panels[1];
  pp.title = "placement: L1 in L2 vs the primitive's end";
  pp.x_label = "t [s]";
  pp.y_label = "m";
  plot::Line& lc = pc.lines.emplace_back();
  plot::Line& lp = pp.lines.emplace_back();
  lc.label = "robot or carried object";
  lp.label = "|x - mu_T|";
  for (const auto& f : record["frames"]) {
    const double t = f["t"].get<double>();
    lc.x.push_back(t);
    lc.y.push_back(f["clearance"].is_number() ? f["clearance"].get<double>() : NAN);
    lp.x.push_back(t);
    lp.y.push_back(f["placement"].is_number() ? f["placement"].get<double>() : NAN);
  }
  pc.hlines.push_back(0.0);
  pp.hlines.push_back(record["outcome"]["thresholds"].value("placement_m", 0.01));
  pp.log_y = true;
  for (const auto& ph : record["phases"]) {
    pc.vlines.push_back(ph["start"].get<double>());
    pp.vlines.push_back(ph["start"].get<double>());
  }
  plot::WriteSvg(fig, path);
}

void PrintSummary(const nlohmann::json& o) {
  auto num = [&](const char* k) { return o[k].is_number() ? o[k].get<double>() : INFINITY; };
  std::printf("request    %s\n", o.value("name", "").c_str());
  std::printf("outcome    %s  (%s)\n", o.value("status", "").c_str(), o.value("message", "").c_str());
  if (!o.contains("placement_error_m")) return;
  std::printf("placement  %.2f mm   tilt %.2f deg\n", num("placement_error_m") * 1000, num("tilt_deg"));
  std::printf("clearance  %.4f m (physical, Bullet)   unplanned contacts %zu\n", num("min_clearance_m"),
              o["unplanned_contacts"].size());
  std::printf("tracking   %.4f rad max   joint-limit margin %.4f\n", num("max_tracking_error_rad"),
              num("joint_limit_margin"));
  std::printf("time       %.2f s simulated in %.2f s (%.1fx real time; %.2f s CPU, %.1fx)\n", num("sim_time_s"),
              num("wall_time_s"), num("real_time_factor"), num("cpu_time_s"), num("cpu_real_time_factor"));
}

int RunExecute(const ExecuteCliOptions& o) {
  nlohmann::json outcome, record;
  try {
    MovementRequest request = LoadRequest(o.request);
    if (!o.solver.empty()) UseBackend(request, o.solver);
    auto session = BuildSession(request);
    Eigen::MatrixXd vias;
    nlohmann::json solve;
    if (o.mean) {
      vias = MeanViaPoints(*session);
      solve = {{"source", "primitive mean"}};
    } else if (!o.result.empty()) {
      const nlohmann::json result = ReadJson(o.result, "--result");
      vias = ViaPointsFromResult(*session, result);
      solve = {{"source", "result"}, {"status", result.value("status", "")}, {"file", o.result}};
    } else {
      const bool tty = !o.json && isatty(fileno(stdout));
      if (tty) std::printf("solving %s ...\n", request.name.c_str()), std::fflush(stdout);
      const nlohmann::json result = SolveRequest(*session);
      vias = ViaPointsFromResult(*session, result);
      solve = {{"source", "solved"}, {"status", result.value("status", "")},
               {"wall_time_s", result["stats"].value("wall_time_s", 0.0)}};
      if (tty) std::printf("executing in the simulation ...\n"), std::fflush(stdout);
    }
    nlohmann::json* rec = o.record.empty() && o.plot.empty() ? nullptr : &record;
    if (o.chart.empty())
      outcome = ExecuteRequest(request, vias, ExecuteOptions{}, rec);
    else
      outcome = ExecuteChart(request, LoadChart(o.chart), vias, ExecuteOptions{}, {}, rec);
    outcome["solve"] = solve;
    if (!record.is_null()) record["outcome"] = outcome;
  } catch (const InputError& e) {
    outcome = InvalidResult(o.request, e.what());
    outcome["success"] = false;
    if (!o.json) std::fprintf(stderr, "motif execute: error: %s\n", e.what());
  }
  if (!o.record.empty() && !record.is_null()) {
    std::ofstream out(o.record);
    if (!out) throw InputError("--record: cannot write '" + o.record + "'");
    out << record.dump() << "\n";
  }
  if (!o.plot.empty() && !record.is_null()) WritePlot(record, o.plot);
  if (o.json)
    std::printf("%s\n", outcome.dump().c_str());
  else
    PrintSummary(outcome);
  return ExecuteExitStatus(outcome);
}

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<ExecuteCliOptions>();
  app.add_option("request", o->request, "request JSON file (see service/movement_request.h)")->required();
  app.add_option("--result", o->result, "execute the via-points of this earlier result (motif solve -o) instead of solving");
  app.add_option("--chart", o->chart, "state chart to run (service/chart.h; default: service/charts/ left, right or bimanual)");
  app.add_flag("--mean", o->mean, "execute the primitive-mean via-points (no optimisation)");
  app.add_option("--solver", o->solver, "backend for the solve (overrides the request)");
  app.add_option("--record", o->record, "write the time series (t, q, object poses, contact events) as JSON (service/execute.h)");
  app.add_option("--plot", o->plot, "write an SVG of clearance and placement over time");
  app.add_flag("--json", o->json, "print the outcome JSON (success, final_object_poses, placement_error_m, ...)");
  app.footer("Exit status: 0 success (measured in physics after settling), 1 executed but failed, 2 invalid input.");
  return [o] { return RunExecute(*o); };
}

MOTIF_COMMAND("execute", "solve a movement request and execute it in the Bullet simulation in closed loop", Setup);

}  // namespace
}  // namespace motif::cli
