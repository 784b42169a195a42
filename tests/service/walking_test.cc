// Walking to the table and the gaze (issue 15; service/walking.h, execute.h WalkOptions and
// GazeOptions): `motif experiment stack --start-distance 1` walks and stacks (real `motif
// serve` and `motif experiment` processes on the test's own DDS domain, unpaced); a robot that
// cannot walk, out of reach, fails naming why; the head keeps L1 in view during a stack.
#include "model/error.h"
#include "service/execute.h"
#include "service/experiment.h"
#include "service/walking.h"
#include "support.h"

#include <cmath>

namespace motif::test {
namespace {

using nlohmann::json;

std::string Text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

const json* FindEvent(const json& events, const std::string& type) {
  for (const json& e : events)
    if (e.value("type", "") == type) return &e;
  return nullptr;
}

class WalkingTest : public ServiceTest {};

// From 1 m before the table the robot walks (the approach moves the base, the object memory
// frozen meanwhile), and the stack succeeds. With and without perception, at once.
TEST_F(WalkingTest, FromOneMetreBeforeTheTableTheRobotWalksAndTheStackSucceeds) {
  StartServer("walk", 1);
  {
    dds::Client client(ClientOn(domain_));
    ASSERT_EQ(client.WaitForServers(1, 20.0), 1);
  }
  struct Run {
    std::string label, out, log;
    pid_t pid;
    bool perception;
  };
  std::vector<Run> runs;
  for (const bool perception : {false, true}) {
    Run r;
    r.label = perception ? "walk_perception" : "walk";
    r.out = (dir_ / r.label).string();
    r.log = r.out + ".txt";
    r.perception = perception;
    std::vector<std::string> args{MOTIF_EXE, "experiment", "stack", "--start-distance", "1", "--speed", "0",
                                  "--domain", std::to_string(domain_), "--out", r.out};
    if (perception) args.push_back("--perception");
    r.pid = Start(args, r.log, r.log);
    runs.push_back(r);
  }
  for (const Run& r : runs) {
    const int rc = Wait(r.pid, 180.0);
    const std::string text = Text(r.log);
    std::printf("%s", text.c_str());
    EXPECT_EQ(rc, 0) << r.label << ":\n" << text;
    ASSERT_TRUE(std::filesystem::exists(r.out + "/report.json")) << text;
    const json rep = ReadJson(r.out + "/report.json");
    EXPECT_TRUE(rep["success"].get<bool>()) << r.label;
    EXPECT_LT(rep["placement_error_m"].get<double>(), 0.01) << r.label;

    // The walk: planned and measured distance about 1 m, in the approach node, before the grasp.
    const json* started = FindEvent(rep["events"], "walk_started");
    const json* ended = FindEvent(rep["events"], "walk_ended");
    const json* prediction = FindEvent(rep["events"], "prediction");
    ASSERT_TRUE(started && ended && prediction) << r.label;
    EXPECT_EQ((*started)["node"], "approach");
    EXPECT_NEAR((*started)["distance_m"].get<double>(), 1.0, 0.1) << r.label;
    EXPECT_NEAR((*ended)["walked_m"].get<double>(), (*started)["distance_m"].get<double>(), 0.03) << r.label;
    EXPECT_EQ((*started)["memory_frozen"].get<bool>(), r.perception);
    const json rec = ReadJson(r.out + "/record.json");
    const json& walk = rec["outcome"]["walk"];
    ASSERT_TRUE(walk.is_object()) << r.label;
    std::printf("%s: walked %.3f m (planned %.3f m) in %.2f s, from (%.3f, %.3f) to (%.3f, %.3f); placement %.2f mm\n",
                r.label.c_str(), walk["walked_m"].get<double>(), walk["distance_m"].get<double>(),
                (*ended)["time_s"].get<double>(), walk["from"][0].get<double>(), walk["from"][1].get<double>(),
                walk["reached"][0].get<double>(), walk["reached"][1].get<double>(),
                1000 * rep["placement_error_m"].get<double>());
    // The base starts 1 m back and ends about where the shipped scene puts it.
    EXPECT_NEAR(walk["from"][0].get<double>(), -1.0, 1e-6);
    EXPECT_NEAR(walk["reached"][0].get<double>(), 0.0, 0.05);

    // The prediction sent with the request includes the walk: its rollout ends with the hand
    // at the grasp (from 1 m back without the walk it would end about 0.5 m short: a critical
    // prediction), and its base at the imitation's start is where the measured base is then
    // (after the walk the reaches hold the base at the stance).
    EXPECT_NEAR((*prediction)["walk_m"].get<double>(), (*started)["distance_m"].get<double>(), 1e-9);
    EXPECT_LT((*prediction)["reach_error_m"].get<double>(), 0.01) << r.label;
    EXPECT_TRUE((*prediction)["critical"].is_null()) << r.label;
    ASSERT_TRUE((*prediction)["predicted_base"].is_array());
    const auto& joints = rec["joints"];
    const int bx = static_cast<int>(std::find(joints.begin(), joints.end(), "base_x") - joints.begin());
    const int by = static_cast<int>(std::find(joints.begin(), joints.end(), "base_y") - joints.begin());
    const json* first_imitation = nullptr;
    for (const json& f : rec["frames"])
      if (f["phase"] == "imitate") {
        first_imitation = &f;
        break;
      }
    ASSERT_NE(first_imitation, nullptr);
    const double dx = (*first_imitation)["q"][bx].get<double>() - (*prediction)["predicted_base"][0].get<double>();
    const double dy = (*first_imitation)["q"][by].get<double>() - (*prediction)["predicted_base"][1].get<double>();
    std::printf("%s: predicted base at the imitation's start off by %.1f mm; predicted reach error %.2f mm\n", r.label.c_str(),
                1000 * std::hypot(dx, dy), 1000 * (*prediction)["reach_error_m"].get<double>());
    EXPECT_GT((*prediction)["predicted_base"][0].get<double>(), -0.3) << r.label << ": the walk is in the prediction";
    EXPECT_LT(std::hypot(dx, dy), 0.01) << r.label;
  }
}

// A robot without base joints (Baxter, from its description) out of reach at the start does
// not walk: the run fails before anything starts, naming the object, the distance and why.
TEST(Walking, RobotWithoutBaseJointsOutOfReachFailsNamingWhy) {
  const std::string baxter = std::string(MOTIF_SOURCE_DIR) + "/model/assets/robots/baxter.json";
  if (!std::filesystem::exists(std::string(MOTIF_SHARED_DIR) + "/robots/baxter")) GTEST_SKIP() << "no ../shared/robots";
  const auto dir = std::filesystem::temp_directory_path() / ("motif_walking_test_" + std::to_string(getpid()));
  ExperimentOptions o;
  o.name = "stack";
  o.robot = baxter;
  o.scene = std::string(MOTIF_SOURCE_DIR) + "/model/assets/scenes/baxter_stack.json";
  o.out = dir.string();
  o.speed = 0;
  o.domain = 1;  // never used: nothing starts
  // In reach where the scene puts it: nothing to say.
  MovementRequest request = LoadRequest(ExperimentRequestPath("stack"));
  request.robot = baxter;
  request.scene = LoadScene(o.scene);
  EXPECT_EQ(OutOfReachWithoutBase(request, 0.02), "");
  // Unitree H1 (its legs locked by its request): the same, in reach at its scene, not 1 m back.
  MovementRequest h1 = LoadRequest(std::string(MOTIF_SOURCE_DIR) + "/service/requests/robots/h1_stack.json");
  EXPECT_EQ(OutOfReachWithoutBase(h1, 0.02), "");
  MoveRobotBack(h1, 1.0);
  const std::string h1_why = OutOfReachWithoutBase(h1, 0.02);
  std::printf("%s\n", h1_why.c_str());
  EXPECT_NE(h1_why.find("robot 'h1' cannot walk"), std::string::npos) << h1_why;
  // 1 m back: the scene moves away (Baxter's base is fixed).
  o.start_distance = 1.0;
  const json r = RunExperiment(o);
  EXPECT_FALSE(r["success"].get<bool>());
  const json* e = FindEvent(r["events"], "out_of_reach");
  ASSERT_NE(e, nullptr) << r.dump(1);
  const std::string why = (*e)["why"];
  std::printf("%s\n", why.c_str());
  EXPECT_NE(why.find("out of reach at the start"), std::string::npos) << why;
  EXPECT_NE(why.find("L1 'cup_red'"), std::string::npos) << why;
  EXPECT_NE(why.find("robot 'baxter' cannot walk"), std::string::npos) << why;
  EXPECT_NE(why.find("names no base joints"), std::string::npos) << why;
  EXPECT_NE(r["events"].back()["message"].get<std::string>().find("out of reach"), std::string::npos);
  EXPECT_EQ(r["sim_time_s"].get<double>(), 0.0);
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}

// With walking switched off the humanoid 1 m back is a robot that cannot walk: the execution
// stops before it moves and says why (the executor's own check, after the perception's look).
TEST(Walking, WalkingOffOutOfReachAbortsBeforeMoving) {
  MovementRequest request = LoadRequest(std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack_left.json");
  MoveRobotBack(request, 1.0);
  EXPECT_NEAR(request.scene.q0.at("base_x"), -1.0, 1e-12);
  const auto session = BuildSession(request);
  ExecuteOptions o;
  o.walk.enabled = false;
  const json out = ExecuteRequest(request, MeanViaPoints(*session), o);
  EXPECT_FALSE(out["success"].get<bool>());
  EXPECT_EQ(out["final_node"], "(aborted)");
  EXPECT_LT(out["sim_time_s"].get<double>(), 1e-9);
  const std::string message = out["message"];
  EXPECT_NE(message.find("out of reach at the start: L1 'cup_red'"), std::string::npos) << message;
  EXPECT_NE(message.find("walking is off"), std::string::npos) << message;
  EXPECT_THROW(MoveRobotBack(request, -0.5), InputError);
  EXPECT_THROW(MoveRobotBack(request, 2.0), InputError);  // base_x would be -3, outside [-2, 2]
}

// The gaze: during a stack (the primitive mean, in process) the red cup (L1) stays in the head
// camera's field of view for most control steps, and the stack succeeds. The shipped scene's
// head already looks at the cups; with the head turned away at the start (pan 1.2 rad, L1 out
// of view) the gaze task brings L1 into view and keeps it there, and without it L1 is out of
// view until the imitation's own gaze task turns the head.
TEST(Walking, GazeKeepsL1InViewDuringTheStack) {
  const MovementRequest request = LoadRequest(std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack_left.json");
  MovementRequest away = request;
  away.scene.q0["head_pan"] = 1.2;
  const auto session = BuildSession(request);
  const Eigen::MatrixXd vias = MeanViaPoints(*session);
  ExecuteOptions on, off;
  off.gaze.enabled = false;
  const json plain = ExecuteRequest(request, vias, on);
  const json with = ExecuteRequest(away, vias, on), without = ExecuteRequest(away, vias, off);
  for (const json* o : {&plain, &with, &without}) ASSERT_TRUE((*o)["gaze"].is_object());
  const double f_plain = plain["gaze"]["l1_in_view_fraction"], f_on = with["gaze"]["l1_in_view_fraction"],
               f_off = without["gaze"]["l1_in_view_fraction"];
  std::printf("L1 in the camera's view: %.3f of %d control steps (shipped scene); head turned away at the start: %.3f with "
              "the gaze task, %.3f without\n",
              f_plain, plain["gaze"]["steps"].get<int>(), f_on, f_off);
  EXPECT_EQ(plain["gaze"]["head_joints"], json({"head_pan", "head_tilt"}));
  EXPECT_EQ(plain["gaze"]["target"], "cup_red");
  EXPECT_GT(plain["gaze"]["steps"].get<int>(), 500);
  EXPECT_GE(f_plain, 0.95);
  EXPECT_GE(f_on, 0.8);  // the head needs about 1 s to turn the 1.2 rad at the cost's bounded rate
  EXPECT_LT(f_off, f_on - 0.2);
  for (const json* o : {&plain, &with}) {
    EXPECT_TRUE((*o)["success"].get<bool>()) << (*o)["message"];
    EXPECT_LT((*o)["placement_error_m"].get<double>(), 0.01);
  }
}

}  // namespace
}  // namespace motif::test
