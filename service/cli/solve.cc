// motif solve: optimise the via-points of a movement request.
#include "model/error.h"
#include "model/safe_io.h"
#include "service/cli/command.h"
#include "service/movement_request.h"
#include "service/solve_plot.h"

#include <cstdio>
#include <fstream>
#include <unistd.h>

namespace motif::cli {
namespace {

struct SolveOptions {
  std::string request;
  std::string solver;
  std::string gradient;
  std::string output;
  std::string plot;
  double time_limit = 0;
  bool json = false;
  const CLI::Option* solver_option = nullptr;  // to tell --solver '' from no --solver
  const CLI::Option* time_limit_option = nullptr;
};

void PrintSummary(const nlohmann::json& r) {
  std::printf("request   %s\n", r.value("name", "").c_str());
  std::printf("status    %s  (%s)\n", r.value("status", "").c_str(), r.value("message", "").c_str());
  if (!r.contains("cost")) return;
  std::printf("solver    %s, %s gradient\n", r.value("solver", "").c_str(), r.value("gradient", "").c_str());
  std::printf("\n%-14s %14s %14s\n", "cost", "initial", "optimised");
  for (auto it = r["cost"].begin(); it != r["cost"].end(); ++it)
    std::printf("%-14s %14.6g %14.6g\n", it.key().c_str(), r["initial_cost"].value(it.key(), 0.0), it->get<double>());
  auto num = [&](const char* k) { return r[k].is_number() ? r[k].get<double>() : INFINITY; };
  if (r["min_clearance"].is_number())
    std::printf("\nclearance %.4f m optimised, %.4f m initial (required %.4f m)\n", num("min_clearance"),
                num("initial_min_clearance"), r.value("clearance", 0.0));
  else
    std::printf("\nclearance: no obstacle pair in the cost (required %.4f m)\n", r.value("clearance", 0.0));
  if (r["check"].is_object())
    std::printf("re-check  %s over %d pairs: tightest %s-%s %.4f m at t = %.2f s (required %.4f m%s)\n",
                r["check"].value("held", false) ? "held" : "FAILED", r["check"].value("pairs", 0),
                r["check"].value("body_a", "").c_str(), r["check"].value("body_b", "").c_str(),
                r["check"]["distance"].is_number() ? r["check"]["distance"].get<double>() : INFINITY,
                r["check"].value("time", 0.0), r["check"].value("required", 0.0),
                r["check"].value("intended_contact", false) ? ", intended contact" : "");
  std::printf("joint-limit margin %.4f\n", num("joint_limit_margin"));
  const auto& st = r["stats"];
  std::printf("iterations %d, evaluations %d, gradients %d, wall time %.3f s\n", st.value("iterations", 0),
              st.value("evaluations", 0), st.value("gradient_evaluations", 0), st.value("wall_time_s", 0.0));
}

// While alive, whatever the solvers print to stdout (Ipopt's log at any print_level) goes to
// stderr instead, so stdout carries only our own output (valid JSON with --json).
class StdoutToStderr {
 public:
  StdoutToStderr() {
    std::fflush(stdout);
    saved_ = ::dup(STDOUT_FILENO);
    if (saved_ >= 0) ::dup2(STDERR_FILENO, STDOUT_FILENO);
  }
  ~StdoutToStderr() {
    std::fflush(stdout);
    if (saved_ >= 0) {
      ::dup2(saved_, STDOUT_FILENO);
      ::close(saved_);
    }
  }
  StdoutToStderr(const StdoutToStderr&) = delete;
  StdoutToStderr& operator=(const StdoutToStderr&) = delete;

 private:
  int saved_ = -1;
};

int RunSolve(const SolveOptions& o) {
  nlohmann::json result;
  try {
    MovementRequest request = LoadRequest(o.request);
    if (o.solver_option && o.solver_option->count() > 0) UseBackend(request, o.solver);
    if (!o.gradient.empty()) {
      if (o.gradient != "adjoint" && o.gradient != "finite-difference")
        throw InputError("--gradient: expected adjoint or finite-difference, got '" + o.gradient + "'");
      request.gradient = o.gradient == "adjoint" ? opt::GradientMode::kAdjoint : opt::GradientMode::kFiniteDifference;
    }
    if (o.time_limit_option && o.time_limit_option->count() > 0) {
      // The same range as the request's own solver.time_limit (movement_request.cc).
      if (!(o.time_limit >= 0 && o.time_limit <= 86400))
        throw InputError("--time-limit: expected a number of seconds in [0, 86400], got " + std::to_string(o.time_limit));
      request.solver.time_limit = o.time_limit;
    }
    StdoutToStderr solver_logs;
    auto session = BuildSession(request);
    result = SolveRequest(*session);
  } catch (const InputError& e) {
    result = InvalidResult(o.request, e.what());
    if (!o.json) std::fprintf(stderr, "motif solve: error: %s\n", e.what());
  }
  if (!o.output.empty()) WriteFileAtomic(o.output, result.dump(1) + "\n", "--output");
  if (!o.plot.empty() && result.contains("trajectory")) {
    WriteSolvePlot(result, o.plot);
    if (!o.json) std::printf("plot      %s\n", o.plot.c_str());
  }
  if (o.json)
    std::printf("%s\n", result.dump().c_str());
  else if (result.contains("cost"))
    PrintSummary(result);
  return ExitStatus(result);
}

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<SolveOptions>();
  app.add_option("request", o->request, "request JSON file (see service/movement_request.h)")->required();
  o->solver_option = app.add_option("--solver", o->solver, "backend: ipopt, lm, slsqp, mma, lbfgs, bobyqa, cobyla (overrides the request)");
  app.add_option("--gradient", o->gradient, "adjoint or finite-difference (overrides the request)");
  o->time_limit_option = app.add_option("--time-limit", o->time_limit, "solver time limit, s, in [0, 86400] (overrides the request's solver.time_limit)");
  app.add_option("-o,--output", o->output, "also write the result JSON to this file");
  app.add_option("--plot", o->plot, "also write an SVG: task trajectories in the mu +/- 2 sigma tube, clearance, cost per iteration");
  app.add_flag("--json", o->json, "print the result JSON (status, message, cost, viapoints, trajectory, ...)");
  app.footer("Exit status: 0 converged, 1 another solver status, 2 invalid input.");
  return [o] { return RunSolve(*o); };
}

MOTIF_COMMAND("solve", "optimise the via-points of a movement request with Ipopt or NLopt", Setup);

}  // namespace
}  // namespace motif::cli
