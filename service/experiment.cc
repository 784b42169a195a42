#include "service/experiment.h"

#include "model/error.h"
#include "model/json_input.h"
#include "model/kinematics.h"
#include "model/scene.h"
#include "service/batch/generate.h"
#include "service/dds/client.h"
#include "solver/movement/robot_description.h"
#include "service/plot/svg_plot.h"
#include "service/walking.h"
#include "solver/learning/demonstrations.h"
#include "solver/learning/learn.h"
#include "solver/learning/task_space.h"
#include "solver/learning/tutor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fcntl.h>
#include <fstream>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

extern char** environ;

namespace motif {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

// The primitive mean is executed without an answer only if its rollout keeps this far from
// every joint limit (rad or m) besides the request's clearance.
constexpr double kMeanLimitMargin = 1e-4;

double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

struct Definition {
  std::string name, request, demo_scene, task, l1, l2;
  unsigned seed;
};

const std::vector<Definition>& Definitions() {
  // The seeds and scenes of service/requests/regenerate.sh: the learnt primitives equal the
  // shipped ones. stack-obstacle and bimanual apply the movement learnt for stack (the paper).
  static const std::vector<Definition> d{
      {"stack", "stack_left", "stack_left", "stack", "cup_red", "cup_blue", 1},
      {"stack-obstacle", "stack_obstacle", "stack_left", "stack", "cup_red", "cup_blue", 1},
      {"rotate", "rotate_box", "rotate_box", "rotate", "cylinder_green", "box_yellow", 2},
      {"bimanual", "bimanual_stack", "stack_left", "stack", "cup_red", "cup_blue", 1}};
  return d;
}

std::string ScenePath(const std::string& name) { return std::string(MOTIF_SOURCE_ROOT) + "/model/assets/scenes/" + name + ".json"; }

// `motif demos` then `motif learn` (service/cli/demos.cc, learn.cc) with their defaults.
learning::Primitive LearnPrimitive(const Definition& d, const fs::path& dir) {
  using namespace learning;
  const Scene scene = LoadScene(ScenePath(d.demo_scene));
  TutorOptions to;
  to.task = ParseTutorTask(d.task, "task");
  to.count = 10;
  to.seed = d.seed;
  const Tutor tutor(SetupFromScene(scene, d.l1, d.l2, to.task), to);
  const std::string csv = (dir / "demos.csv").string();
  SaveDemonstrations(tutor.Generate(), csv);
  const DemonstrationSet set = LoadDemonstrations(csv);
  LearnOptions lo;
  lo.name = d.task;
  TaskSpace space;
  space.l1 = d.l1;
  space.l2 = d.l2;
  bool segmented = false;
  const std::vector<Demonstration> demos = PrepareDemonstrations(set, space, lo, &segmented);
  space = ChooseTaskSpace(demos, d.l1, d.l2, set.source);
  for (const SceneObject& o : scene.objects)
    if (o.name == d.l2) space.l2_symmetry = o.symmetry;
  LearnResult r = LearnFromTrajectories(ProjectDemonstrations(demos, space, set.source), space, lo, set.source);
  SavePrimitive(r.primitive, (dir / "primitive.json").string());
  return r.primitive;
}

std::string SelfExe() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw std::runtime_error("cannot find the motif executable (/proc/self/exe)");
  buf[n] = 0;
  return buf;
}

// A `motif serve` child for the run; SIGTERM (then SIGKILL) when it goes out of scope.
class ServerProcess {
 public:
  // `robot`: the request's robot (description or URDF path; empty or the bundled humanoid's:
  // the server's default), served as `--robot NAME=PATH` under the name the client sends.
  ServerProcess(int domain, const std::string& log, const std::string& motif, const std::string& robot = "") {
    const std::string exe = motif.empty() ? SelfExe() : motif;
    const std::string d = std::to_string(domain), id = "experiment-" + std::to_string(getpid());
    std::vector<std::string> args{exe, "serve", "--domain", d, "--workers", "1", "--id", id};
    if (const std::string name = dds::RobotName(robot); !name.empty()) args.insert(args.end(), {"--robot", name + "=" + robot});
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int rc = posix_spawn(&pid_, exe.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) throw std::runtime_error("cannot start motif serve: " + std::string(std::strerror(rc)));
  }
  ~ServerProcess() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    int st = 0;
    const auto t0 = Clock::now();
    while (waitpid(pid_, &st, WNOHANG) == 0) {
      if (Since(t0) > 5.0) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &st, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
};

void WritePlots(const json& record, const json& outcome, const fs::path& dir, const std::string& title) {
  {
    plot::Figure fig;
    fig.title = title + ": clearance to the obstacles (Bullet, robot or carried object)";
    fig.panels.resize(1);
    plot::Panel& p = fig.panels[0];
    p.x_label = "t [s]";
    p.y_label = "m";
    plot::Line& l = p.lines.emplace_back();
    l.label = "min distance";
    for (const json& f : record["frames"]) {
      l.x.push_back(f["t"].get<double>());
      l.y.push_back(f["clearance"].is_number() ? f["clearance"].get<double>() : NAN);
    }
    p.hlines.push_back(0.0);
    for (const json& ph : outcome["phases"]) p.vlines.push_back(ph["start"].get<double>());
    plot::WriteSvg(fig, (dir / "clearance.svg").string());
  }
  {
    const json& im = outcome["imitation"];
    plot::Figure fig;
    fig.title = title + ": executed task trajectory in the mu +/- 2 sigma tube (" +
                (im["source"].is_string() ? im["source"].get<std::string>() : std::string("not executed")) + ")";
    fig.columns = 3;
    const int d = static_cast<int>(im["components"].size());
    fig.panels.resize(d);
    for (int c = 0; c < d; ++c) {
      plot::Panel& p = fig.panels[c];
      p.title = im["components"][c].get<std::string>();
      p.x_label = "t [s] from the movement's start";
      p.y_label = c < 3 ? "m" : "rad";
      plot::Band band;
      band.label = "mu +/- 2 sigma";
      plot::Line mean, x;
      mean.label = "mu";
      mean.dash = "4 3";
      x.label = "executed (measured)";
      for (std::size_t k = 0; k < im["t"].size(); ++k) {
        const double t = im["t"][k], m = im["mean"][k][c], s = im["std"][k][c];
        band.x.push_back(t);
        band.lower.push_back(m - 2 * s);
        band.upper.push_back(m + 2 * s);
        mean.x.push_back(t);
        mean.y.push_back(m);
        x.x.push_back(t);
        x.y.push_back(im["x"][k][c]);
      }
      p.bands.push_back(band);
      p.lines.push_back(mean);
      p.lines.push_back(x);
    }
    if (d == 0) fig.panels.resize(1);
    plot::WriteSvg(fig, (dir / "tube.svg").string());
  }
  {
    plot::Figure fig;
    fig.title = title + ": state-chart nodes over time";
    fig.panel_width = 700;
    fig.panels.resize(1);
    plot::Panel& p = fig.panels[0];
    p.x_label = "t [s]";
    p.y_label = "node (in order of entry)";
    int k = 0;
    for (const json& ph : outcome["phases"]) {
      plot::Line& l = p.lines.emplace_back();
      l.x = {ph["start"].get<double>(), ph["end"].get<double>()};
      l.y = {static_cast<double>(k), static_cast<double>(k)};
      l.width = 8;
      l.label = ph["name"].get<std::string>();
      ++k;
    }
    for (const json& e : outcome["chart_events"])
      if (e["type"] == "grasp_closed" || e["type"] == "released" || e["type"] == "answer" || e["type"] == "prediction")
        p.vlines.push_back(e["t"].get<double>());
    if (p.lines.empty()) p.lines.emplace_back().x = {0.0}, p.lines.back().y = {0.0};
    plot::WriteSvg(fig, (dir / "timeline.svg").string());
  }
}

// The joint the look pans (execute.h PerceptionOptions::scan_joint): from the description's head
// camera up, the first joint that turns about a vertical axis (within 25° at the start) and is
// neither a base joint nor locked: head_pan on the humanoid and on Baxter; none ("") if no such.
std::string ScanJoint(const MovementSession& s) {
  const movement::Robot& robot = *s.movement->spec().robot;
  const Model& m = *s.model;
  std::set<std::string> skip(robot.description.base_joints.begin(), robot.description.base_joints.end());
  skip.insert(robot.description.locked_joints.begin(), robot.description.locked_joints.end());
  skip.insert(s.request.lock.begin(), s.request.lock.end());
  Data d(m);
  ForwardKinematics(m, d, s.q_start);
  for (int b = m.FindBody(robot.description.head_camera); b > 0; b = m.body(b).parent) {
    const Joint& j = m.body(b).joint;
    if (!j.moving() || j.type == JointType::kPrismatic || j.q_index < 0 || !j.mimic_of.empty()) continue;
    const std::string& name = m.coordinate(j.q_index).name;
    if (skip.count(name)) continue;
    if (std::abs((d.X_WB[b].linear() * j.axis).z()) > std::cos(25.0 * M_PI / 180.0)) return name;
  }
  return "";
}

// 4-5. The controller executes the chart for `request` with the server(s) of `client`; the
// imitation's request goes out at the reach. Writes DIR/report.json (and, when `full`,
// record.json and the plots). `server` (may be null) is stopped when the execution has ended.
json RunChart(const ExperimentOptions& o, const StateChart& chart, const MovementRequest& request, dds::Client& client,
              int domain, const fs::path& dir, Clock::time_point t_start, bool full,
              std::unique_ptr<ServerProcess>* server) {
  const bool tty = o.progress && isatty(fileno(stdout));
  auto session = BuildSession(request);  // the joints' names
  std::unique_ptr<MovementSession> predicted;
  Eigen::MatrixXd mean_vias;
  double mean_clearance = std::numeric_limits<double>::infinity();
  double mean_margin = std::numeric_limits<double>::infinity();  // joint limits along the mean's rollout
  std::string mean_margin_joint;
  bool mean_free = false;
  std::string request_id, request_error;
  Clock::time_point sent{}, answered{};
  std::optional<dds::Answer> answer;
  double hold_start = -1.0, no_server_since = -1.0;
  Clock::time_point run_start = Clock::now();

  ChartHooks hooks;
  hooks.on_request = [&](const MovementRequest& perceived, const Eigen::VectorXd& q, double) -> json {
    MovementRequest rq = perceived;  // the memory's estimates and binding (with perception)
    rq.have_q0 = true;
    rq.q0.clear();
    for (int i = 0; i < session->model->nq(); ++i) rq.q0[session->model->coordinate(i).name] = q[i];
    try {
      predicted = BuildSession(rq);
      const opt::MovementEvaluation ev = predicted->problem->EvaluateDetailed(predicted->problem->initial());
      mean_clearance = predicted->movement->MinimumClearance(ev.rollout.q);
      for (const movement::GroupMargin& g : predicted->movement->JointLimitMargins(ev.rollout.q))
        if (g.margin < mean_margin) mean_margin = g.margin, mean_margin_joint = g.joint;
      // Not pinned at a limit either: the rollout's IK stops a joint at its limit (margin 0),
      // where physics overshoots it.
      mean_free = mean_clearance >= rq.clearance && mean_margin > kMeanLimitMargin;
      mean_vias = MeanViaPoints(*predicted);
    } catch (const InputError& e) {
      request_error = e.what();
      return {{"request_error", request_error}};
    }
    request_id = client.Submit(rq);
    sent = Clock::now();
    return {{"request_id", request_id},
            {"domain", domain},
            {"mean_min_clearance_m", Finite(mean_clearance)},
            {"required_clearance_m", rq.clearance},
            {"mean_joint_limit_margin", Finite(mean_margin)},
            {"mean_joint_limit_joint", mean_margin_joint},
            {"mean_collision_free", mean_free}};
  };
  hooks.answer_ready = [&]() {
    if (!answer && !request_id.empty()) {
      answer = client.Wait(request_id, 0.0);
      if (answer) answered = Clock::now();
    }
    return answer.has_value();
  };
  hooks.imitation = [&](double t) -> ImitationChoice {
    hooks.answer_ready();
    ImitationChoice c;
    std::string answer_note;
    if (answer) {
      const std::string status = answer->result.value("status", "");
      try {
        c.via_points = ViaPointsFromResult(*predicted, answer->result);
        c.source = "optimised";
        c.why = "answer of server " + answer->server_id + ", status " + status;
        return c;
      } catch (const InputError& e) {
        const std::string message = answer->result.value("message", "");
        answer_note = "the answer (status " + status + (message.empty() ? "" : ": " + message) +
                      ") has no usable via-points: " + e.what() + "; ";
      }
    }
    char clear[320];
    std::snprintf(clear, sizeof clear,
                  "the primitive mean keeps %.4f m clearance (required %.3f m) and a joint-limit margin of %.4f%s%s "
                  "by prediction",
                  mean_clearance, request.clearance, mean_margin, mean_margin_joint.empty() ? "" : " at ",
                  mean_margin_joint.c_str());
    if (!predicted) std::snprintf(clear, sizeof clear, "no prediction (%s)", request_error.c_str());
    if (mean_free && predicted) {
      c.via_points = mean_vias;
      c.source = "primitive mean";
      c.why = answer_note + "no optimised answer when the imitation started; " + clear;
      return c;
    }
    if (hold_start < 0) hold_start = t;
    const int live = client.WaitForServers(1, 0.0);
    if (live < 1 && no_server_since < 0) no_server_since = t;
    if (live >= 1) no_server_since = -1.0;
    const std::string mean_why =
        predicted ? std::string(mean_clearance < request.clearance ? "the primitive mean collides by prediction ("
                                                                   : "the primitive mean runs into a joint limit by prediction (") +
                        clear + ")"
                  : clear;
    if (!answer_note.empty() || (no_server_since >= 0 && t - no_server_since > 2.0) || t - hold_start > 60.0) {
      c.kind = ImitationChoice::Kind::kAbort;
      c.why = answer_note + (answer_note.empty() ? "no optimised answer (" + std::string(live < 1 ? "no live optimisation server" : "waited 60 s") + ")" : std::string()) +
              " and " + mean_why + ": held position and stopped";
      return c;
    }
    c.kind = ImitationChoice::Kind::kHold;
    c.why = "waiting for the optimised movement: " + mean_why;
    if (o.speed == 0.0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return c;
  };
  hooks.on_event = [&](const json& e) {
    if (o.on_event) o.on_event(e);
    if (tty && e.value("type", "") == "entered")
      std::printf("  %6.2f s  %s\n", e["t"].get<double>(), e["node"].get<std::string>().c_str()), std::fflush(stdout);
  };
  hooks.on_step = [&](const StepInfo& s) {
    hooks.answer_ready();
    if (o.on_step) o.on_step(s);
    if (o.speed > 0) std::this_thread::sleep_until(run_start + std::chrono::duration_cast<Clock::duration>(
                                                                  std::chrono::duration<double>(s.t / o.speed)));
  };

  ExecuteOptions eo;
  eo.confirm_critical = o.yes;
  eo.perception.enabled = o.perception || !o.tutor_shake.empty();
  if (eo.perception.enabled) {  // the robot's own camera and head (CheckRobot said it has a camera)
    eo.perception.camera_body = session->movement->spec().robot->description.head_camera;
    eo.perception.scan_joint = ScanJoint(*session);
  }
  for (const std::string& s : o.tutor_shake) eo.perception.excite.emplace_back(s, 1.0);
  eo.perturbations = o.perturbations;
  json record;
  if (tty) std::printf("%s: executing the chart \"%s\" in Bullet (%.3gx real time) ...\n", o.name.c_str(), chart.name.c_str(), o.speed), std::fflush(stdout);
  run_start = Clock::now();
  json outcome = ExecuteChart(request, chart, Eigen::MatrixXd(), eo, hooks, &record);
  // An answer that came after the movement started still counts for the optimisation time.
  hooks.answer_ready();
  if (server) server->reset();

  // 5. The report.
  json events = outcome["chart_events"];
  events.push_back({{"t", outcome["sim_time_s"]}, {"type", "outcome"}, {"message", outcome["message"]}});
  const double opt_time = answer ? std::chrono::duration<double>(answered - sent).count() : NAN;
  json report{{"experiment", o.name.empty() ? request.name : o.name},
              {"success", outcome["success"]},
              {"final_poses", outcome["final_object_poses"]},
              {"placement_error_m", outcome["placement_error_m"]},
              {"tilt_deg", outcome["tilt_deg"]},
              {"min_clearance_m", outcome["min_clearance_m"]},
              {"imitation_error", outcome["imitation"]["error"]},
              {"optimisation_time_s", Finite(opt_time)},
              {"stall_s", outcome["stall_s"]},
              {"joint_limit_margin", outcome["joint_limit_margin"]},
              {"events", events},
              {"sim_time_s", outcome["sim_time_s"]},
              {"wall_time_s", Since(t_start)}};
  // With perception: what the camera and the memory gave, beside the report (whose fields are
  // issue 14's).
  if (!outcome["perception"].is_null()) std::ofstream(dir / "perception.json") << outcome["perception"].dump(1) << "\n";
  record["outcome"] = outcome;
  {
    std::ofstream f(dir / "report.json");
    f << report.dump(2) << "\n";
    if (!f) throw InputError("--out: cannot write " + (dir / "report.json").string());
    if (full) {
      std::ofstream r(dir / "record.json");
      r << record.dump() << "\n";
    }
  }
  if (full) WritePlots(record, outcome, dir, "motif experiment " + o.name + " (" + o.hand + ")");
  return report;
}

}  // namespace

const std::vector<std::string>& ExperimentNames() {
  static const std::vector<std::string> n{"stack", "stack-obstacle", "rotate", "bimanual"};
  return n;
}

std::string ExperimentRequestPath(const std::string& name) {
  for (const Definition& d : Definitions())
    if (d.name == name) return std::string(MOTIF_SERVICE_DIR) + "/requests/" + d.request + ".json";
  throw InputError("unknown experiment \"" + name + "\" (expected stack, stack-obstacle, rotate or bimanual)");
}

namespace {

// The checks a single run and a sweep share, then --out created and the chart loaded (validated
// before anything runs). `def` is the named experiment, or nullptr for one given by --request.
struct Prepared {
  const Definition* def;
  fs::path dir;
  StateChart chart;
};

// The report of a run that cannot start: an object out of reach on a robot that cannot walk
// (the report's fields as RunChart's; nothing measured).
json UnreachableReport(const std::string& name, const MovementRequest& request, const std::string& why, const fs::path& dir,
                       Clock::time_point t_start) {
  json poses = json::object();
  for (const SceneObject& so : request.scene.objects) {
    if (so.parent != "world") continue;
    const Eigen::Quaterniond q(so.X_PO.linear());
    const Vec3 p = so.X_PO.translation();
    poses[so.name] = {{"xyz", {p.x(), p.y(), p.z()}}, {"quat", {q.w(), q.x(), q.y(), q.z()}}};
  }
  const std::string message = "aborted: " + why;
  json report{{"experiment", name},
              {"success", false},
              {"final_poses", poses},
              {"placement_error_m", nullptr},
              {"tilt_deg", nullptr},
              {"min_clearance_m", nullptr},
              {"imitation_error", nullptr},
              {"optimisation_time_s", nullptr},
              {"stall_s", 0.0},
              {"joint_limit_margin", nullptr},
              {"events", {{{"t", 0.0}, {"type", "out_of_reach"}, {"can_walk", false}, {"why", why}},
                          {{"t", 0.0}, {"type", "outcome"}, {"message", message}}}},
              {"sim_time_s", 0.0},
              {"wall_time_s", Since(t_start)}};
  std::ofstream f(dir / "report.json");
  f << report.dump(2) << "\n";
  if (!f) throw InputError("--out: cannot write " + (dir / "report.json").string());
  return report;
}

Prepared Prepare(const ExperimentOptions& o) {
  const auto it = std::find_if(Definitions().begin(), Definitions().end(), [&](const Definition& d) { return d.name == o.name; });
  if (it == Definitions().end() && o.request.empty())
    throw InputError("experiment: unknown experiment \"" + o.name + "\" (expected stack, stack-obstacle, rotate or bimanual)");
  if (o.hand != "left" && o.hand != "right") throw InputError("--hand: expected left or right, got \"" + o.hand + "\"");
  if (o.name == "bimanual" && o.hand != "left")
    throw InputError("--hand: the bimanual experiment holds L2 in the right hand and L1 in the left (--hand left)");
  if (!(o.speed >= 0.0) || !std::isfinite(o.speed)) throw InputError("--speed: expected a number >= 0");
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw InputError("--out: cannot create '" + o.out + "': " + ec.message());
  return {it == Definitions().end() ? nullptr : &*it, fs::path(o.out),
          LoadChart(o.chart.empty() ? ShippedChartPath(o.name == "bimanual" ? "bimanual" : o.hand) : o.chart)};
}

// --robot: the description's path, absolute (the server child reads the same file).
std::string RobotFile(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError("--robot: cannot read '" + path + "' (expected a robot description file)");
  return fs::absolute(path).lexically_normal().string();
}

// --robot without --scene: the experiment's scene placed for that robot (experiment.h), or ""
// for the bundled humanoid (the experiment's own scene).
std::string RobotScenePath(const std::string& robot_file, const Definition& def) {
  const std::string name = SharedRobot(robot_file)->description.name;
  if (name == "humanoid") return "";
  std::string experiment = def.name;
  std::replace(experiment.begin(), experiment.end(), '-', '_');
  const std::string path = ScenePath(name + "_" + experiment);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw InputError("--robot: no scene of the experiment \"" + def.name + "\" for robot '" + name + "': expected " + path +
                     " (or give --scene)");
  return path;
}

// What the experiment needs of the robot, checked before anything runs: every hand the chart
// grasps with (a hand of the description, or a body of a bare URDF), and a head camera for
// perception.
void CheckRobot(const ExperimentOptions& o, const StateChart& chart, const MovementRequest& request) {
  const auto robot = SharedRobot(request.robot);
  const movement::RobotDescription& d = robot->description;
  const std::string what = "robot '" + d.name + "' (" + (d.source.empty() ? request.robot : d.source) + ")";
  std::string hands;
  for (const movement::HandDescription& h : d.hands) hands += (hands.empty() ? "\"" : ", \"") + h.name + "\"";
  for (const auto& [linked, hand] : chart.hands)
    if (!d.FindHand(hand) && (!d.hands.empty() || robot->model.FindBody(hand) < 0))
      throw InputError((o.robot.empty() ? std::string("experiment: ") : std::string("--robot: ")) + what +
                       " has no hand \"" + hand + "\", which the chart \"" + chart.name + "\" grasps " + linked +
                       " with (its hands: " + (hands.empty() ? std::string("none") : hands) + ")");
  if ((o.perception || !o.tutor_shake.empty()) && d.head_camera.empty())
    throw InputError("--perception: " + what + " has no head camera (\"head_camera\" in its description)");
}

}  // namespace

json RunExperiment(const ExperimentOptions& o) {
  const auto t_start = Clock::now();
  const auto [def, dir, chart] = Prepare(o);

  // 1-2. Demonstrations → primitive → request (or a given request with its primitive).
  const bool tty = o.progress && isatty(fileno(stdout));
  MovementRequest request;
  if (o.request.empty()) {
    if (tty) std::printf("%s: demonstrations and learning ...\n", o.name.c_str()), std::fflush(stdout);
    const learning::Primitive primitive = LearnPrimitive(*def, dir);
    request = LoadRequest(std::string(MOTIF_SERVICE_DIR) + "/requests/" + def->request + ".json");
    request.name = o.name;
    request.primitive = primitive;
  } else {
    request = LoadRequest(o.request);
  }
  request.hand = o.hand;
  if (!o.robot.empty()) request.robot = RobotFile(o.robot);
  if (!o.scene.empty())
    request.scene = LoadScene(o.scene);
  else if (!o.robot.empty() && o.request.empty())
    if (const std::string path = RobotScenePath(request.robot, *def); !path.empty()) request.scene = LoadScene(path);
  if (!o.solver.empty()) UseBackend(request, o.solver);
  CheckRobot(o, chart, request);
  MoveRobotBack(request, o.start_distance);
  // A robot that cannot walk, out of reach at the start: a failed run, named, before anything starts.
  if (const std::string why = OutOfReachWithoutBase(request, ExecuteOptions().walk.reach_tolerance); !why.empty())
    return UnreachableReport(o.name.empty() ? request.name : o.name, request, why, dir, t_start);
  auto session = BuildSession(request);  // validates the request; names of the joints

  // 3. The server.
  if (!std::getenv("CYCLONEDDS_URI"))
    setenv("CYCLONEDDS_URI", ("file://" + std::string(MOTIF_SERVICE_DIR) + "/dds/cyclonedds-loopback.xml").c_str(), 1);
  // Its own server on a domain of 220-229 (the service tests use 20-219); two experiments that
  // meet on one domain share their servers, which answer each its own requests.
  const int domain = o.domain >= 0 ? o.domain : 220 + static_cast<int>(getpid() % 10);
  std::unique_ptr<ServerProcess> server;
  if (o.domain < 0 && o.start_server)
    server = std::make_unique<ServerProcess>(domain, (dir / "serve.log").string(), o.motif_exe, request.robot);
  dds::ClientOptions co;
  co.domain = domain;
  dds::Client client(co);
  if (tty) std::printf("%s: waiting for the optimisation server on DDS domain %d ...\n", o.name.c_str(), domain), std::fflush(stdout);
  const int servers = client.WaitForServers(1, server ? 20.0 : 2.0);
  if (server && servers < 1)
    throw std::runtime_error("the motif serve started for the run did not announce itself within 20 s (see " +
                             (dir / "serve.log").string() + ")");

  return RunChart(o, chart, request, client, domain, dir, t_start, true, &server);
}

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string CsvField(const json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  if (v.is_number()) {
    char b[64];
    std::snprintf(b, sizeof b, "%.6g", v.get<double>());
    return b;
  }
  std::string t = v.is_string() ? v.get<std::string>() : v.dump();
  std::string q = "\"";
  for (char c : t) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

void ProgressBar(int done, int total, int ok, double wall) {
  constexpr int kWidth = 30;
  const int fill = total ? done * kWidth / total : kWidth;
  std::fprintf(stderr, "\r  [%s%s] %d/%d runs, %d succeeded, %.0f s", std::string(fill, '#').c_str(),
               std::string(kWidth - fill, ' ').c_str(), done, total, ok, wall);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

}  // namespace

std::string SweepSummaryText(const json& s) {
  auto num = [&](const char* k) { return s[k].is_number() ? s[k].get<double>() : NAN; };
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "sweep %s (%s hand, seed %lld): %d of %d runs succeeded (success fraction %.3f)\n"
                "  median placement error %.2f mm; min clearance over the runs %.4f m\n"
                "  wall time %.1f s for the sweep (median %.2f s per run)\n",
                s["experiment"].get<std::string>().c_str(), s["hand"].get<std::string>().c_str(),
                s["seed"].get<long long>(), s["successes"].get<int>(), s["runs"].get<int>(), num("success_fraction"),
                num("median_placement_error_m") * 1000, num("min_clearance_m"), num("wall_time_s"),
                num("median_run_wall_time_s"));
  return buf;
}

json RunSweep(const ExperimentOptions& o) {
  const auto t_start = Clock::now();
  if (o.sweep < 1 || o.sweep > 10000) throw InputError("--sweep: expected 1 ... 10000 variations, got " + std::to_string(o.sweep));
  if (!o.request.empty()) throw InputError("--sweep: runs the experiment's own request (not with --request)");
  const auto [def, dir, chart] = Prepare(o);  // --request is refused above: def is set

  // The primitive, learnt once; the base request and its scene's JSON.
  const bool tty = o.progress && isatty(fileno(stdout));
  if (tty) std::printf("%s: demonstrations and learning ...\n", o.name.c_str()), std::fflush(stdout);
  const learning::Primitive primitive = LearnPrimitive(*def, dir);
  const std::string request_path = std::string(MOTIF_SERVICE_DIR) + "/requests/" + def->request + ".json";
  MovementRequest base = LoadRequest(request_path);
  base.name = o.name;
  base.primitive = primitive;
  base.hand = o.hand;
  if (!o.robot.empty()) base.robot = RobotFile(o.robot);
  if (!o.solver.empty()) UseBackend(base, o.solver);
  json base_scene;
  std::string scene_path = o.scene;
  if (scene_path.empty() && !o.robot.empty()) scene_path = RobotScenePath(base.robot, *def);
  if (scene_path.empty()) {
    const json rq = LoadJsonFile(request_path, "request");
    if (rq["scene"].is_string())
      scene_path = (fs::path(request_path).parent_path() / rq["scene"].get<std::string>()).lexically_normal().string();
    else
      base_scene = rq["scene"];
  }
  if (!scene_path.empty()) base_scene = LoadJsonFile(scene_path, "scene file");
  if (!base_scene.is_object() || !base_scene.contains("objects") || !base_scene["objects"].is_array())
    throw InputError((scene_path.empty() ? std::string("scene") : scene_path) + ": expected a scene with \"objects\"");
  // The start posture the variations perturb: the scene's q0 over the description's rest
  // posture (the start of the movement and of the execution); the locked joints stay at it.
  const movement::RobotDescription& description = SharedRobot(base.robot)->description;
  if (!description.rest_posture.empty() && !base_scene.contains("robot")) base_scene["robot"] = json::object();
  for (const auto& [j, v] : description.rest_posture)
    if (!base_scene["robot"].contains("q0") || !base_scene["robot"]["q0"].contains(j)) base_scene["robot"]["q0"][j] = v;
  base.scene = ParseScene(base_scene.dump(), scene_path.empty() ? "scene" : scene_path);
  CheckRobot(o, chart, base);
  const auto base_session = BuildSession(base);  // validates; the robot's joints for the posture

  // One server for the sweep.
  if (!std::getenv("CYCLONEDDS_URI"))
    setenv("CYCLONEDDS_URI", ("file://" + std::string(MOTIF_SERVICE_DIR) + "/dds/cyclonedds-loopback.xml").c_str(), 1);
  const int domain = o.domain >= 0 ? o.domain : 220 + static_cast<int>(getpid() % 10);
  std::unique_ptr<ServerProcess> server;
  if (o.domain < 0 && o.start_server)
    server = std::make_unique<ServerProcess>(domain, (dir / "serve.log").string(), o.motif_exe, base.robot);
  dds::ClientOptions co;
  co.domain = domain;
  dds::Client client(co);
  const int servers = client.WaitForServers(1, server ? 20.0 : 5.0);
  if (servers < 1)
    throw std::runtime_error(server ? "the motif serve started for the sweep did not announce itself within 20 s (see " +
                                          (dir / "serve.log").string() + ")"
                                    : "no motif serve on DDS domain " + std::to_string(domain));

  batch::GenerateOptions go;  // bench-gen's ranges
  ExperimentOptions run_options = o;
  run_options.progress = false;
  json draws = json::array();
  std::ofstream csv(dir / "sweep.csv");
  if (!csv) throw InputError("--out: cannot write " + (dir / "sweep.csv").string());
  csv << "run,seed,attempts,success,placement_error_m,tilt_deg,min_clearance_m,imitation_error,optimisation_time_s,"
         "stall_s,source,sim_time_s,wall_time_s,message\n";
  int ok = 0;
  std::vector<double> placements, walls, clearances;
  std::vector<double> xs, ys_place, ys_clear;
  if (tty) ProgressBar(0, o.sweep, 0, 0.0);
  for (int i = 0; i < o.sweep; ++i) {
    const auto t_run = Clock::now();
    const long long run_seed = o.seed * 1000003LL + i;
    std::mt19937 rng(static_cast<std::uint32_t>(run_seed));
    MovementRequest request = base;
    json drawn, scene;
    std::string why;
    int attempt = 0;
    bool valid = false;
    char name[32];
    std::snprintf(name, sizeof name, "run_%03d", i);
    for (; attempt < go.max_attempts && !valid; ++attempt) {
      scene = batch::DrawSceneVariation(base_scene, *base_session->model, go, rng, &drawn);
      for (const std::string& j : description.locked_joints) {
        const json held = base_scene.contains("robot") && base_scene["robot"].contains("q0") && base_scene["robot"]["q0"].contains(j)
                              ? base_scene["robot"]["q0"][j]
                              : json(0.0);
        scene["robot"]["q0"][j] = held;
        if (drawn.contains("q0") && drawn["q0"].contains(j)) drawn["q0"][j] = held;
      }
      if (const std::string pair = batch::SceneOverlap(scene); !pair.empty()) {
        why = "objects overlap: " + pair;
        continue;
      }
      try {
        request.scene = ParseScene(scene.dump(), std::string(name) + " scene");
        MoveRobotBack(request, o.start_distance);
        BuildSession(request);
        valid = true;
      } catch (const InputError& e) {
        why = e.what();
      }
    }
    if (!valid)
      throw InputError("--sweep: variation " + std::to_string(i) + ": no valid draw in " + std::to_string(go.max_attempts) +
                       " attempts (last: " + why + ")");
    const fs::path run_dir = dir / name;
    fs::create_directories(run_dir);
    std::ofstream(run_dir / "scene.json") << scene.dump(1) << "\n";
    run_options.out = run_dir.string();
    json report;
    std::string source, message;
    try {
      report = RunChart(run_options, chart, request, client, domain, run_dir, t_run, false, nullptr);
      for (const json& e : report["events"]) {
        if (e.value("type", "") == "imitation") source = e.value("source", "");
        if (e.value("type", "") == "outcome") message = e.value("message", "");
      }
    } catch (const InputError& e) {  // a variation the controller cannot execute: a failed run
      report = {{"success", false}, {"placement_error_m", nullptr}, {"tilt_deg", nullptr}, {"min_clearance_m", nullptr},
                {"imitation_error", nullptr}, {"optimisation_time_s", nullptr}, {"stall_s", nullptr},
                {"sim_time_s", nullptr}, {"wall_time_s", Since(t_run)}};
      message = std::string("invalid: ") + e.what();
    }
    const bool success = report["success"].get<bool>();
    ok += success;
    if (report["placement_error_m"].is_number()) placements.push_back(report["placement_error_m"].get<double>());
    if (report["min_clearance_m"].is_number()) clearances.push_back(report["min_clearance_m"].get<double>());
    walls.push_back(report["wall_time_s"].get<double>());
    xs.push_back(i);
    ys_place.push_back(report["placement_error_m"].is_number() ? 1000 * report["placement_error_m"].get<double>() : NAN);
    ys_clear.push_back(report["min_clearance_m"].is_number() ? report["min_clearance_m"].get<double>() : NAN);
    csv << i << "," << run_seed << "," << attempt << "," << (success ? 1 : 0);
    for (const char* k : {"placement_error_m", "tilt_deg", "min_clearance_m", "imitation_error", "optimisation_time_s",
                          "stall_s"})
      csv << "," << CsvField(report[k]);
    csv << "," << CsvField(source) << "," << CsvField(report["sim_time_s"]) << "," << CsvField(report["wall_time_s"]) << ","
        << CsvField(message) << "\n";
    csv.flush();
    draws.push_back({{"run", i}, {"seed", run_seed}, {"attempts", attempt}, {"draw", drawn}, {"success", success}});
    if (tty) ProgressBar(i + 1, o.sweep, ok, Since(t_start));
  }
  server.reset();
  const double clear_min = clearances.empty() ? NAN : *std::min_element(clearances.begin(), clearances.end());
  json summary{{"experiment", o.name},
               {"hand", o.hand},
               {"seed", o.seed},
               {"runs", o.sweep},
               {"successes", ok},
               {"success_fraction", double(ok) / o.sweep},
               {"median_placement_error_m", Finite(Median(placements))},
               {"min_clearance_m", Finite(clear_min)},
               {"wall_time_s", Since(t_start)},
               {"median_run_wall_time_s", Finite(Median(walls))},
               {"speed", o.speed}};
  {
    std::ofstream f(dir / "sweep.json");
    f << json{{"summary", summary},
              {"ranges",
               {{"object_xy_m", go.object_xy},
                {"obstacle_xy_m", go.obstacle_xy},
                {"obstacle_yaw_rad", go.obstacle_yaw},
                {"obstacle_scale", {go.obstacle_scale_lo, go.obstacle_scale_hi}},
                {"posture_rad", go.posture}}},
              {"rng", "run i: std::mt19937(seed * 1000003 + i), uniform draws (motif bench-gen)"},
              {"runs", draws}}
             .dump(1)
      << "\n";
    std::ofstream md(dir / "summary.md");
    md << "# motif experiment " << o.name << " --sweep " << o.sweep << " --seed " << o.seed << "\n\n```\n"
       << SweepSummaryText(summary) << "```\n\nOne row per run in sweep.csv; the draws in sweep.json.\n";
    if (!md) throw InputError("--out: cannot write " + (dir / "summary.md").string());
  }
  {
    plot::Figure fig;
    fig.title = "motif experiment " + o.name + " --sweep " + std::to_string(o.sweep) + ": per run";
    fig.panels.resize(2);
    fig.panels[0].x_label = fig.panels[1].x_label = "run";
    fig.panels[0].y_label = "placement error [mm]";
    fig.panels[1].y_label = "min clearance [m]";
    plot::Line& a = fig.panels[0].lines.emplace_back();
    a.label = "placement error";
    a.markers = true;
    a.x = xs;
    a.y = ys_place;
    fig.panels[0].hlines.push_back(10.0);
    plot::Line& b = fig.panels[1].lines.emplace_back();
    b.label = "min clearance";
    b.markers = true;
    b.x = xs;
    b.y = ys_clear;
    fig.panels[1].hlines.push_back(0.0);
    plot::WriteSvg(fig, (dir / "sweep.svg").string());
  }
  return summary;
}

}  // namespace motif
