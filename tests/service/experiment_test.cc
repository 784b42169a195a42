// The paper's experiments end to end (`motif experiment`, service/experiment.h) and the
// controller node (`motif control`): real `motif serve` processes on loopback DDS, the state
// chart executed in Bullet. Experiments of one test run at once (they mostly wait for the
// wall clock); each test has its own DDS domain and kills what it started.
#include "control.h"  // generated from idl/control.idl
#include "service/dds/dds.h"
#include "support.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace motif::test {
namespace {

using nlohmann::json;

class ExperimentTest : public ServiceTest {
 protected:
  struct Run {
    pid_t pid;
    std::string out;
    std::string log;
  };
  Run StartExperiment(const std::string& label, std::vector<std::string> args) {
    Run r;
    r.out = (dir_ / label).string();
    r.log = (dir_ / (label + ".txt")).string();
    std::vector<std::string> a{MOTIF_EXE, "experiment"};
    // Paced runs go kPaceScale times slower in a time-scaled (sanitized) build, so that the
    // optimisation still has the reach's wall time (support/time_scale.h).
    const auto speed = std::find(args.begin(), args.end(), "--speed");
    if (speed == args.end()) {
      args.insert(args.end(), {"--speed", Pace(1.0)});
    } else if (speed + 1 != args.end()) {
      speed[1] = Pace(std::stod(speed[1]));
    }
    a.insert(a.end(), args.begin(), args.end());
    a.insert(a.end(), {"--out", r.out});
    r.pid = Start(a, r.log, r.log);
    return r;
  }
  // A paced experiment's --speed in this build (0, unpaced, stays 0).
  static std::string Pace(double speed) {
    std::ostringstream o;
    o << speed / kPaceScale;
    return o.str();
  }
  json Finish(const Run& r, int expected_exit) {
    const int rc = Wait(r.pid, 120.0);
    std::ifstream in(r.log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(rc, expected_exit) << r.out << ":\n" << text;
    std::printf("%s", text.c_str());
    if (!std::filesystem::exists(r.out + "/report.json")) {
      ADD_FAILURE() << "no report.json in " << r.out;
      return json::object();
    }
    return ReadJson(r.out + "/report.json");
  }
  static int EventIndex(const json& report, const std::string& type, const std::string& key = "",
                        const std::string& value = "") {
    for (std::size_t i = 0; i < report["events"].size(); ++i) {
      const json& e = report["events"][i];
      if (e.value("type", "") == type && (key.empty() || e.value(key, "") == value)) return static_cast<int>(i);
    }
    return -1;
  }
  static std::string Source(const json& report) {
    const int i = EventIndex(report, "imitation");
    return i < 0 ? "" : report["events"][i].value("source", "");
  }
  // Length of L1's path in the world during the imitation node (record.json).
  static double L1Path(const std::string& out, const std::string& l1 = "cup_red") {
    const json rec = ReadJson(out + "/record.json");
    const auto& objects = rec["objects"];
    const int k = static_cast<int>(std::find(objects.begin(), objects.end(), l1) - objects.begin());
    double len = 0.0;
    const json* prev = nullptr;
    for (const json& f : rec["frames"]) {
      if (f["phase"] != "imitate") continue;
      if (prev) {
        double d2 = 0;
        for (int i = 0; i < 3; ++i) d2 += std::pow(f["objects"][k][i].get<double>() - (*prev)["objects"][k][i].get<double>(), 2);
        len += std::sqrt(d2);
      }
      prev = &f;
    }
    return len;
  }
  void CheckLeftHand(const std::vector<std::string>& names);
  // The robot stands still exactly while the optimiser is still working: stall_s is the time
  // from entering the imitation to the answer (0 when the answer came first, within one control
  // period otherwise). Checked on every run; on a machine that is not overloaded the answer
  // must also come first (the optimisation ends within the preparatory movement).
  static void CheckStall(const json& r, const std::string& name) {
    const int answer = EventIndex(r, "answer"), entered = EventIndex(r, "entered", "node", "imitate");
    ASSERT_GE(answer, 0) << name;
    ASSERT_GE(entered, 0) << name;
    const double waited = std::max(0.0, r["events"][answer]["t"].get<double>() - r["events"][entered]["t"].get<double>());
    if (Source(r) == "optimised") {
      EXPECT_NEAR(r["stall_s"].get<double>(), waited, 0.011) << name << ": stall_s against the answer's lateness";
    } else {
      // The mean ran (collision-free by prediction) instead of waiting: no stall at all.
      EXPECT_EQ(Source(r), "mean") << name;
      EXPECT_EQ(r["stall_s"].get<double>(), 0.0) << name;
    }
    if (Overloaded()) {
      std::printf("%s: load average above 2 per core: stall_s %.2f (the answer %.2f s after the imitation began)\n",
                  name.c_str(), r["stall_s"].get<double>(), waited);
    } else {
      EXPECT_EQ(r["stall_s"].get<double>(), 0.0) << name;
      EXPECT_LT(answer, EventIndex(r, "imitation")) << name << ": the answer came before the imitation started";
    }
  }
  static void CheckReportFields(const json& r) {
    std::vector<std::string> keys;
    for (auto it = r.begin(); it != r.end(); ++it) keys.push_back(it.key());
    EXPECT_EQ(keys, (std::vector<std::string>{"events", "experiment", "final_poses", "imitation_error", "joint_limit_margin",
                                               "min_clearance_m", "optimisation_time_s", "placement_error_m", "sim_time_s",
                                               "stall_s", "success", "tilt_deg", "wall_time_s"}));
  }
};

// The experiments with the left hand, two at a time, each with its own server: success, the
// optimised movement executed without a stall (asserted when the machine is not overloaded:
// the optimisation must end within the 2.8 s reach); with the obstacle the clearance holds; the
// bimanual run goes through the body-schema changes of Fig. 6 b in order.
void ExperimentTest::CheckLeftHand(const std::vector<std::string>& names) {
  std::map<std::string, Run> runs;
  for (const std::string& e : names) runs[e] = StartExperiment(e, {e});
  for (auto& [name, run] : runs) {
    const json r = Finish(run, 0);
    if (r.empty()) continue;
    CheckReportFields(r);
    EXPECT_TRUE(r["success"].get<bool>()) << name;
    // A late answer on an overloaded machine lets a collision-free mean run instead (CheckStall).
    if (!Overloaded() || Source(r) != "mean") {
      EXPECT_EQ(Source(r), "optimised") << name;
    }
    EXPECT_TRUE(r["optimisation_time_s"].is_number()) << name;
    EXPECT_LT(r["placement_error_m"].get<double>(), 0.01) << name;
    EXPECT_TRUE(r["imitation_error"].is_number()) << name;
    CheckStall(r, name);
    for (const char* svg : {"clearance.svg", "tube.svg", "timeline.svg"})
      EXPECT_TRUE(std::filesystem::exists(run.out + "/" + svg)) << name << " " << svg;
    if (name == "stack-obstacle") {
      ASSERT_TRUE(r["min_clearance_m"].is_number());
      EXPECT_GE(r["min_clearance_m"].get<double>(), 0.0);
    }
    if (name == "bimanual") {
      // Fig. 6 b: L2 (cup_blue) into the right hand, L1 (cup_red) into the left, the coordinated
      // movement, L2 put down and released, then L1 released.
      const int g2 = EventIndex(r, "grasp_closed", "object", "cup_blue");
      const int g1 = EventIndex(r, "grasp_closed", "object", "cup_red");
      const int im = EventIndex(r, "entered", "node", "imitate");
      const int pl = EventIndex(r, "entered", "node", "place");
      const int r2 = EventIndex(r, "released", "object", "cup_blue");
      const int r1 = EventIndex(r, "released", "object", "cup_red");
      EXPECT_TRUE(g2 >= 0 && g2 < g1 && g1 < im && im < pl && pl < r2 && r2 < r1)
          << g2 << " " << g1 << " " << im << " " << pl << " " << r2 << " " << r1;
      EXPECT_EQ(r["events"][g2]["hand"], "right_grasp");
      EXPECT_EQ(r["events"][g1]["hand"], "left_grasp");
    }
  }
}

TEST_F(ExperimentTest, StackAndRotateSucceedWithTheLeftHand) { CheckLeftHand({"stack", "rotate"}); }
TEST_F(ExperimentTest, StackObstacleAndBimanualSucceedWithTheLeftHand) { CheckLeftHand({"stack-obstacle", "bimanual"}); }

// stack and stack-obstacle with the right hand.
TEST_F(ExperimentTest, RightHandStacks) {
  const Run right = StartExperiment("stack_right", {"stack", "--hand", "right"});
  const Run right_ob = StartExperiment("stack_obstacle_right", {"stack-obstacle", "--hand", "right"});
  for (const Run* r : {&right, &right_ob}) {
    const json rep = Finish(*r, 0);
    if (rep.empty()) continue;
    EXPECT_TRUE(rep["success"].get<bool>());
    CheckStall(rep, r->out);
    const int g = EventIndex(rep, "grasp_closed");
    ASSERT_GE(g, 0);
    EXPECT_EQ(rep["events"][g]["hand"], "right_grasp");
    if (r == &right_ob) {
      ASSERT_TRUE(rep["min_clearance_m"].is_number());
      EXPECT_GE(rep["min_clearance_m"].get<double>(), 0.0);
    }
  }
}

// Without the obstacle the executed path is shorter than with it, and it still succeeds.
TEST_F(ExperimentTest, WithoutTheObstacleThePathIsShorter) {
  json scene = ReadJson(std::string(MOTIF_SOURCE_DIR) + "/model/assets/scenes/stack_obstacle.json");
  json objects = json::array();
  for (const json& o : scene["objects"])
    if (o.value("role", "") != "obstacle") objects.push_back(o);
  ASSERT_LT(objects.size(), scene["objects"].size());
  scene["objects"] = objects;
  const std::string free_scene = (dir_ / "no_obstacle.json").string();
  std::ofstream(free_scene) << scene.dump(1);

  const Run with = StartExperiment("with_obstacle", {"stack-obstacle"});
  const Run without = StartExperiment("without_obstacle", {"stack-obstacle", "--scene", free_scene});
  const json w = Finish(with, 0), wo = Finish(without, 0);
  if (w.empty() || wo.empty()) return;
  EXPECT_TRUE(wo["success"].get<bool>());
  EXPECT_TRUE(wo["min_clearance_m"].is_null() || wo["min_clearance_m"].get<double>() >= 0.0);
  const double path_with = L1Path(with.out), path_without = L1Path(without.out);
  std::printf("L1 path during the imitation: %.4f m with the obstacle, %.4f m without\n", path_with, path_without);
  EXPECT_LT(path_without, path_with - 0.005);
}

// The server is killed before the request: the stack executes the primitive mean (collision-
// free by prediction); stack-obstacle holds (its mean collides by prediction), says why, and fails.
TEST_F(ExperimentTest, ServerKilledBeforeTheRequest) {
  const pid_t server = StartServer("doomed", 1);
  {
    dds::Client client(ClientOn(domain_));
    ASSERT_EQ(client.WaitForServers(1, 20.0), 1);
  }
  kill(server, SIGKILL);
  Wait(server, 5.0);
  const std::string d = std::to_string(domain_);
  const Run stack = StartExperiment("stack", {"stack", "--domain", d, "--speed", "2"});
  const Run obstacle = StartExperiment("obstacle", {"stack-obstacle", "--domain", d, "--speed", "2"});
  const json s = Finish(stack, 0);
  const json o = Finish(obstacle, 1);
  if (!s.empty()) {
    EXPECT_TRUE(s["success"].get<bool>());
    EXPECT_EQ(Source(s), "primitive mean");
    const int i = EventIndex(s, "imitation");
    ASSERT_GE(i, 0);
    EXPECT_NE(s["events"][i]["why"].get<std::string>().find("no optimised answer"), std::string::npos);
    EXPECT_TRUE(s["optimisation_time_s"].is_null());
  }
  if (!o.empty()) {
    CheckReportFields(o);
    EXPECT_FALSE(o["success"].get<bool>());
    EXPECT_EQ(EventIndex(o, "imitation"), -1);  // the mean was not executed
    const int h = EventIndex(o, "holding");
    ASSERT_GE(h, 0);
    EXPECT_NE(o["events"][h]["why"].get<std::string>().find("collides by prediction"), std::string::npos);
    const int a = EventIndex(o, "abort");
    ASSERT_GE(a, 0);
    EXPECT_NE(o["events"][a]["why"].get<std::string>().find("no live optimisation server"), std::string::npos);
    EXPECT_GT(o["stall_s"].get<double>(), 1.0);
  }
}

// motif control publishes typed robot state, object states, active node and events.
TEST_F(ExperimentTest, ControlNodePublishesOnDds) {
  StartServer("control-server", 1);
  dds::Entity participant(dds_create_participant(static_cast<dds_domainid_t>(domain_), nullptr, nullptr));
  ASSERT_GT(participant.get(), 0);
  auto reader = [&](const dds_topic_descriptor_t* desc, const char* name, bool reliable, bool durable, int depth,
                    dds::Entity& topic) {
    dds::Qos q;
    if (reliable)
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    else
      dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_durability(q.get(), durable ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, depth);
    topic = dds::Entity(dds_create_topic(participant.get(), desc, name, q.get(), nullptr));
    return dds::Entity(dds_create_reader(participant.get(), topic.get(), q.get(), nullptr));
  };
  dds::Entity te, tn, ts, to;
  dds::Entity events = reader(&motif_ControlEvent_desc, "motif_ControlEvent", true, true, 256, te);
  dds::Entity nodes = reader(&motif_ActiveNode_desc, "motif_ActiveNode", true, true, 64, tn);
  dds::Entity states = reader(&motif_RobotState_desc, "motif_RobotState", false, false, 1, ts);
  dds::Entity objects = reader(&motif_ObjectStates_desc, "motif_ObjectStates", false, false, 1, to);
  {
    dds::Client client(ClientOn(domain_));
    ASSERT_EQ(client.WaitForServers(1, 20.0), 1);
  }
  const pid_t ctl = Start({MOTIF_EXE, "control", "--domain", std::to_string(domain_), "--experiment", "stack", "--speed",
                           Pace(2.0), "--id", "ctl-test", "--out", (dir_ / "control").string()},
                          (dir_ / "control.txt").string(), (dir_ / "control.txt").string());
  std::vector<std::string> types, entered;
  int state_samples = 0, object_samples = 0, nq = 0, nobj = 0;
  bool grasped_seen = false;
  const Clock::time_point t0 = Clock::now();
  int rc = -2;
  while (Since(t0) < Scaled(60.0)) {
    {
      dds::Loan l(events.get(), 64);
      for (int i = 0; i < l.size(); ++i)
        if (l.valid(i)) {
          const auto& e = l.at<motif_ControlEvent>(i);
          EXPECT_EQ(dds::Str(e.controller_id), "ctl-test");
          types.push_back(dds::Str(e.type));
        }
    }
    {
      dds::Loan l(nodes.get(), 64);
      for (int i = 0; i < l.size(); ++i)
        if (l.valid(i)) entered.push_back(dds::Str(l.at<motif_ActiveNode>(i).node));
    }
    {
      dds::Loan l(states.get(), 64);
      for (int i = 0; i < l.size(); ++i)
        if (l.valid(i)) ++state_samples, nq = static_cast<int>(l.at<motif_RobotState>(i).q._length);
    }
    {
      dds::Loan l(objects.get(), 64);
      for (int i = 0; i < l.size(); ++i)
        if (l.valid(i)) {
          const auto& o = l.at<motif_ObjectStates>(i);
          ++object_samples;
          nobj = static_cast<int>(o.objects._length);
          for (uint32_t k = 0; k < o.objects._length; ++k) grasped_seen |= o.objects._buffer[k].grasped;
        }
    }
    int st = 0;
    if (rc == -2 && waitpid(ctl, &st, WNOHANG) == ctl) {
      Forget(ctl);
      rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last samples
      continue;
    }
    if (rc != -2) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(rc, 0);
  auto has = [](const std::vector<std::string>& v, const std::string& x) { return std::find(v.begin(), v.end(), x) != v.end(); };
  for (const char* t : {"entered", "prediction", "answer", "grasp_closed", "imitation", "released", "outcome"})
    EXPECT_TRUE(has(types, t)) << t;
  for (const char* n : {"prepare", "approach", "reach", "grasp", "imitate", "release", "retract", "settle", "done"})
    EXPECT_TRUE(has(entered, n)) << n;
  EXPECT_GT(state_samples, 50);
  EXPECT_GT(object_samples, 50);
  EXPECT_GT(nq, 10);
  EXPECT_GE(nobj, 3);
  EXPECT_TRUE(grasped_seen);
  std::printf("control: %zu events, %zu nodes, %d robot-state and %d object-state samples read\n", types.size(),
              entered.size(), state_samples, object_samples);
}

// A malformed chart is rejected before anything runs, naming the node (exit status 2).
TEST_F(ExperimentTest, MalformedChartIsRejectedNamingTheNode) {
  json chart = ReadJson(std::string(MOTIF_SOURCE_DIR) + "/service/charts/left.json");
  chart["nodes"]["release"]["transitions"][0]["to"] = "retrat";
  const std::string bad = (dir_ / "bad_chart.json").string();
  std::ofstream(bad) << chart.dump(1);
  for (const std::string& cmd : {std::string("control"), std::string("experiment")}) {
    std::vector<std::string> args{MOTIF_EXE, cmd};
    if (cmd == "experiment") args.push_back("stack");
    args.insert(args.end(), {"--chart", bad, "--domain", std::to_string(domain_), "--out", (dir_ / cmd).string()});
    const std::string log = (dir_ / (cmd + ".err")).string();
    EXPECT_EQ(Wait(Start(args, log, log), 30.0), 2) << cmd;
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("node \"release\""), std::string::npos) << text;
    EXPECT_NE(text.find("unknown node \"retrat\""), std::string::npos) << text;
  }
}

// The generalisation sweep (--sweep): 10 seeded variations of stack-obstacle (placements,
// obstacle yaw and size, start posture), unpaced, one server of the test's for the whole sweep.
// Its success fraction is printed; at least 9 of 10 succeed; sweep.csv has a row per run.
TEST_F(ExperimentTest, SweepOfTenStackObstacleVariations) {
  StartServer("sweep", 1);
  {
    dds::Client client(ClientOn(domain_));
    ASSERT_EQ(client.WaitForServers(1, 20.0), 1);
  }
  const std::string out = (dir_ / "sweep").string(), log = (dir_ / "sweep.txt").string();
  const int rc = Wait(Start({MOTIF_EXE, "experiment", "stack-obstacle", "--sweep", "10", "--seed", "1", "--speed", "0",
                             "--domain", std::to_string(domain_), "--out", out},
                            log, log),
                      300.0);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::printf("%s", text.c_str());
  EXPECT_TRUE(rc == 0 || rc == 1) << text;
  ASSERT_TRUE(std::filesystem::exists(out + "/sweep.csv")) << text;
  EXPECT_TRUE(std::filesystem::exists(out + "/summary.md"));
  EXPECT_TRUE(std::filesystem::exists(out + "/sweep.svg"));
  std::ifstream csv(out + "/sweep.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("run,seed,attempts,success,placement_error_m", 0), 0u) << line;
  int rows = 0, ok = 0;
  while (std::getline(csv, line)) {
    ++rows;
    // run,seed,attempts,success,...
    std::size_t c = 0;
    for (int k = 0; k < 3; ++k) c = line.find(',', c) + 1;
    ok += line.compare(c, 2, "1,") == 0;
  }
  EXPECT_EQ(rows, 10);
  const json summary = ReadJson(out + "/sweep.json")["summary"];
  EXPECT_EQ(summary["successes"].get<int>(), ok);
  std::printf("stack-obstacle sweep: success fraction %.2f (%d of %d)\n", summary["success_fraction"].get<double>(), ok, rows);
  EXPECT_GE(ok, 9) << text;
  EXPECT_NE(text.find("success fraction"), std::string::npos) << text;
}

// Perception (the default): the tutor shakes the blue cup (saliency 0.7 < the red cup's 0.9);
// the memory's attention binds it as L1, and it is the one moved onto the red cup.
TEST_F(ExperimentTest, TutorShakeMakesTheShakenCupL1) {
  StartServer("shake", 1);
  {
    dds::Client client(ClientOn(domain_));
    ASSERT_EQ(client.WaitForServers(1, 20.0), 1);
  }
  const Run run = StartExperiment("shake", {"stack", "--tutor-shake", "cup_blue", "--speed", "0", "--domain",
                                            std::to_string(domain_)});
  const json r = Finish(run, 0);
  ASSERT_FALSE(r.empty());
  EXPECT_TRUE(r["success"].get<bool>());
  const json p = ReadJson(run.out + "/perception.json");
  EXPECT_EQ(p["attention"]["L1"], "cup_blue");
  EXPECT_EQ(p["attention"]["L2"], "cup_red");
  EXPECT_EQ(p["attention"]["excited"], json({"cup_blue"}));
  const json& blue = r["final_poses"]["cup_blue"]["xyz"];
  const json& red = r["final_poses"]["cup_red"]["xyz"];
  EXPECT_NEAR(red[0].get<double>(), 0.42, 0.01);
  EXPECT_NEAR(red[1].get<double>(), 0.22, 0.01);
  EXPECT_LT(std::hypot(blue[0].get<double>() - red[0].get<double>(), blue[1].get<double>() - red[1].get<double>()), 0.01);
  EXPECT_GT(blue[2].get<double>(), red[2].get<double>() + 0.01);
  EXPECT_GE(EventIndex(r, "grasp_closed", "object", "cup_blue"), 0);
}

}  // namespace
}  // namespace motif::test
