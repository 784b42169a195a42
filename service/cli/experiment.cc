// motif experiment NAME: one of the paper's four experiments end to end (service/experiment.h).
#include "service/cli/command.h"
#include "service/experiment.h"

#include <cmath>
#include <cstdio>

namespace motif::cli {
namespace {

void PrintReport(const nlohmann::json& r, const std::string& dir) {
  auto num = [&](const char* k) { return r[k].is_number() ? r[k].get<double>() : NAN; };
  std::string how = "?", note;
  for (const auto& e : r["events"]) {
    if (e.value("type", "") == "imitation") how = e.value("source", "?");
    if (e.value("type", "") == "holding" || e.value("type", "") == "abort") note = e.value("why", "");
  }
  std::string message;
  if (!r["events"].empty()) message = r["events"].back().value("message", "");
  std::printf("experiment %s: %s (%s)\n", r["experiment"].get<std::string>().c_str(),
              r["success"].get<bool>() ? "success" : "FAILED", message.c_str());
  std::printf("  placement %.2f mm, tilt %.2f deg, min clearance %.4f m, imitation error %.3f (Mahalanobis)\n",
              num("placement_error_m") * 1000, num("tilt_deg"), num("min_clearance_m"), num("imitation_error"));
  std::printf("  movement: %s; optimisation %.3f s while reaching, stall %.2f s; joint-limit margin %.4f\n", how.c_str(),
              num("optimisation_time_s"), num("stall_s"), num("joint_limit_margin"));
  if (!note.empty()) std::printf("  note: %s\n", note.c_str());
  std::printf("  %.2f s simulated, %.2f s wall; report and plots in %s/\n", num("sim_time_s"), num("wall_time_s"),
              dir.c_str());
}

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<ExperimentOptions>();
  auto json_out = std::make_shared<bool>(false);
  app.add_option("name", o->name, "stack, stack-obstacle, rotate or bimanual (the paper's experiments a-d)")->required();
  app.add_option("--hand", o->hand, "left (default) or right: the hand that carries L1 (bimanual: left)");
  app.add_option("--scene", o->scene, "scene file instead of the experiment's (model/assets/scenes/)");
  app.add_option("--chart", o->chart, "state chart instead of the shipped one (service/charts/, service/chart.h)");
  app.add_option("--solver", o->solver, "optimisation backend instead of the request's (ipopt, nlopt-..., lm)");
  app.add_option("--out", o->out, "directory for report.json, record.json and the plots (default ./experiment)");
  app.add_option("--domain", o->domain,
                 "use the motif serve already running on this DDS domain (default: start one for the run)");
  app.add_option("--speed", o->speed,
                 "simulated seconds per wall-clock second (default 1: real time, as a robot; 0: as fast as possible)");
  app.add_flag("--yes", o->yes, "confirm critical predictions (collision, joint limit, unreachable target) automatically");
  app.add_flag("--json", *json_out, "print report.json instead of the summary");
  app.add_option("--sweep", o->sweep,
                 "run N seeded variations of the scene (placements, obstacle yaw and size, start posture; the ranges "
                 "of bench-gen) with one server: DIR/sweep.csv, DIR/summary.md");
  app.add_option("--seed", o->seed, "seed of the sweep's variations (default 1)");
  app.add_option("--tutor-shake", o->tutor_shake,
                 "the tutor shakes OBJECT before the movement (its saliency rises: it becomes L1 by the attention rules)");
  app.add_flag("--perception", o->perception,
               "object poses and linked objects from the head camera and the object memory (look 1 s, head scan) "
               "instead of the simulator's ground truth (implied by --tutor-shake)");
  app.add_option("--start-distance", o->start_distance,
                 "start M metres further back from the table (the base moved back along its facing direction): the "
                 "approach walks to a stance in front of the table first (robots with a planar base)");
  app.add_option("--robot", o->robot,
                 "robot description (model/assets/robots/*.json) instead of the humanoid, the same learnt primitive; "
                 "scene: --scene, else model/assets/scenes/<its name>_<experiment, - as _>.json (baxter_stack.json)");
  app.footer(
      "Demonstrations -> learnt primitive -> motif serve -> the controller runs the state chart in Bullet; the\n"
      "imitation's optimisation is requested over DDS when the reach starts. Exit status: 0 success, 1 failed,\n"
      "2 invalid input, 3 other errors\n"
      "(--sweep: 0 when every run succeeded, 1 otherwise). Uses CYCLONEDDS_URI (default: service/dds/cyclonedds-loopback.xml).");
  return [o, json_out] {
    o->progress = !*json_out;
    if (o->sweep != 0) {  // exit 0 only when every run succeeded
      const nlohmann::json summary = RunSweep(*o);
      if (*json_out)
        std::printf("%s\n", summary.dump().c_str());
      else
        std::printf("%s  runs in %s/sweep.csv, summary in %s/summary.md\n", SweepSummaryText(summary).c_str(),
                    o->out.c_str(), o->out.c_str());
      return summary["successes"].get<int>() == summary["runs"].get<int>() ? 0 : 1;
    }
    const nlohmann::json report = RunExperiment(*o);
    if (*json_out)
      std::printf("%s\n", report.dump().c_str());
    else
      PrintReport(report, o->out);
    return report["success"].get<bool>() ? 0 : 1;
  };
}

MOTIF_COMMAND("experiment", "run one of the paper's experiments end to end (learn, serve, execute the state chart)", Setup);

}  // namespace
}  // namespace motif::cli
