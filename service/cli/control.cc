// motif control: the controller node. Runs the state chart in closed loop against the Bullet
// world, asks the `motif serve` on its DDS domain for the imitation's optimised movement, and
// publishes robot state, object states, the active node and the chart's events on DDS
// (idl/control.idl, service/control_node.h). Same code as `motif experiment`
// (service/experiment.h), without starting a server.
#include "model/error.h"
#include "service/cli/command.h"
#include "service/control_node.h"
#include "service/experiment.h"

#include <cstdio>
#include <unistd.h>

namespace motif::cli {
namespace {

struct ControlCliOptions {
  ExperimentOptions run;
  std::string id;
  std::string experiment = "stack";
  bool json = false;
};

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<ControlCliOptions>();
  o->run.domain = 0;
  o->run.out = "control";
  app.add_option("--experiment", o->experiment,
                 "the movement to run: stack (default), stack-obstacle, rotate or bimanual (its shipped request and primitive)");
  app.add_option("--request", o->run.request, "a movement request file instead (service/movement_request.h)");
  app.add_option("--scene", o->run.scene, "scene file instead of the request's");
  app.add_option("--robot", o->run.robot, "robot description (profile) instead of the request's");
  app.add_option("--hand", o->run.hand, "left (default) or right");
  app.add_option("--chart", o->run.chart, "state chart (default: the shipped one of the hand, or bimanual)");
  app.add_option("--domain", o->run.domain, "DDS domain of the optimisation server(s) and of the publications (default 0)");
  app.add_option("--id", o->id, "controller id in the published messages (default control-<pid>)");
  app.add_option("--speed", o->run.speed, "simulated seconds per wall-clock second (default 1: real time)");
  app.add_option("--out", o->run.out, "directory for report.json, record.json and the plots (default ./control)");
  app.add_flag("--yes", o->run.yes, "confirm critical predictions automatically");
  app.add_flag("--json", o->json, "print report.json at the end");
  app.footer(
      "Publishes motif_RobotState, motif_ObjectStates, motif_ActiveNode and motif_ControlEvent (idl/control.idl).\n"
      "Exit status: 0 success, 1 failed, 2 invalid input (e.g. a malformed chart, naming the node), 3 other errors.");
  return [o] {
    ExperimentOptions& r = o->run;
    if (r.request.empty()) {
      r.request = ExperimentRequestPath(o->experiment);
      r.name = o->experiment;
      if (r.chart.empty() && o->experiment == "bimanual") r.chart = ShippedChartPath("bimanual");
    }
    if (r.domain < 0) throw InputError("--domain: expected a DDS domain id >= 0");
    r.start_server = false;
    r.progress = !o->json;
    // The chart is validated before anything is published.
    if (!r.chart.empty()) (void)LoadChart(r.chart);
    dds::ControlPublisher pub(r.domain, o->id.empty() ? "control-" + std::to_string(getpid()) : o->id);
    r.on_event = [&pub](const nlohmann::json& e) { pub.Event(e); };
    r.on_step = [&pub](const StepInfo& s) { pub.Step(s); };
    const nlohmann::json report = RunExperiment(r);
    pub.Event(report["events"].back());  // the outcome
    if (o->json) std::printf("%s\n", report.dump().c_str());
    else
      std::printf("control %s: %s; %lld events published on domain %d as '%s'; report in %s/\n",
                  report["experiment"].get<std::string>().c_str(), report["success"].get<bool>() ? "success" : "FAILED",
                  pub.events_written(), r.domain, pub.id().c_str(), r.out.c_str());
    return report["success"].get<bool>() ? 0 : 1;
  };
}

MOTIF_COMMAND("control", "the controller node: runs the state chart in Bullet, asks motif serve over DDS, publishes its state",
              Setup);

}  // namespace
}  // namespace motif::cli
