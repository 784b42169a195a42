// The stack experiment on other robots, in physics (issue 15, "Other robots, in physics"):
// `motif experiment stack --robot DESCRIPTION` on Baxter and on Unitree H1 (../shared/robots,
// referenced, not copied) from their descriptions alone, the primitive learnt on the humanoid's
// demonstrations; and `motif execute` on H1, whose 4-DOF arms reach by position and approach
// axis ("reach": "position_axis"). Real processes: one `motif serve` on this test's own DDS
// domain serves both robots; the runs are unpaced (--speed 0) but for stack-obstacle.
#include "service/support.h"

#include <cmath>
#include <map>
#include <sstream>

namespace motif::test {
namespace {

using nlohmann::json;

std::string Source(const std::string& rel) { return std::string(MOTIF_SOURCE_DIR) + "/" + rel; }

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

class RobotsExperimentTest : public ServiceTest {
 protected:
  struct Run {
    pid_t pid;
    std::string out, log;
  };
  // `motif ARGS`, stdout and stderr to DIR/label.txt (stderr to label.err with `own_stderr`).
  Run Start(const std::string& label, std::vector<std::string> args, bool own_stderr = false) {
    Run r{-1, (dir_ / label).string(), (dir_ / (label + ".txt")).string()};
    std::vector<std::string> a{MOTIF_EXE};
    a.insert(a.end(), args.begin(), args.end());
    r.pid = ServiceTest::Start(a, r.log, own_stderr ? (dir_ / (label + ".err")).string() : r.log);
    return r;
  }
  // Unpaced, or paced at `speed` simulated s per wall s (divided by kPaceScale, time_scale.h).
  Run Experiment(const std::string& label, std::vector<std::string> args, double speed = 0.0) {
    args.insert(args.begin(), "experiment");
    std::ostringstream pace;
    pace << speed / kPaceScale;
    args.insert(args.end(), {"--speed", pace.str(), "--domain", std::to_string(domain_), "--out", (dir_ / label).string()});
    return Start(label, args);
  }
  // Exit status (asserted) and the output.
  std::string Finish(const Run& r, int expected_exit, double timeout = 120.0) {
    const int rc = Wait(r.pid, timeout);
    const std::string text = Slurp(r.log);
    EXPECT_EQ(rc, expected_exit) << r.out << ":\n" << text;
    std::printf("%s", text.c_str());
    return text;
  }
  static int EventIndex(const json& report, const std::string& type) {
    for (std::size_t i = 0; i < report["events"].size(); ++i)
      if (report["events"][i].value("type", "") == type) return static_cast<int>(i);
    return -1;
  }
};

// stack on Baxter and on H1: success in Bullet (placement within 1 cm, tilt within 5°), each
// hand of the description grasping (Baxter's gripper frame, H1's forearm frame), H1's locked
// legs still, and the primitive the humanoid's: the demonstrations are exactly those of the
// humanoid's experiment (the synthetic tutor on the humanoid's scene, seed 1) and the learnt
// primitive equals the shipped one (service/requests/stack.primitive.json, which
// service/requests/regenerate.sh learns from them).
TEST_F(RobotsExperimentTest, StackSucceedsOnBaxterAndH1WithTheHumanoidsPrimitive) {
  StartServer("robots", 2,
              {"--robot", "baxter=" + Source("model/assets/robots/baxter.json"), "--robot",
               "h1=" + Source("model/assets/robots/h1.json")});
  // The humanoid's demonstrations, as `motif demos` writes them for its stack experiment.
  const std::string humanoid_demos = (dir_ / "humanoid_demos.csv").string();
  const Run demos = Start("demos", {"demos", "--scene", Source("model/assets/scenes/stack_left.json"), "--task", "stack",
                                    "--l1", "cup_red", "--l2", "cup_blue", "--count", "10", "--seed", "1", "-o",
                                    humanoid_demos});
  const std::map<std::string, std::string> grasp_frame{{"baxter", "left_gripper"}, {"h1", "left_grasp"}};
  std::map<std::string, Run> runs;
  // Unpaced, except in a sanitized build: there the answer comes after the unpaced reach, and the
  // primitive mean Baxter then runs places 12 mm off (sanitizer run); paced, the optimised
  // movement is what runs, as in Release.
  const double speed = kTimeScale > 1 ? 1.0 : 0.0;
  for (const auto& [robot, frame] : grasp_frame)
    runs[robot] = Experiment(robot, {"stack", "--robot", Source("model/assets/robots/" + robot + ".json")}, speed);
  Finish(demos, 0, 30.0);
  const json shipped = ReadJson(Source("service/requests/stack.primitive.json"));
  for (const auto& [robot, run] : runs) {
    Finish(run, 0);
    ASSERT_TRUE(std::filesystem::exists(run.out + "/report.json")) << robot;
    const json r = ReadJson(run.out + "/report.json");
    EXPECT_TRUE(r["success"].get<bool>()) << robot;
    EXPECT_LT(r["placement_error_m"].get<double>(), 0.01) << robot;
    EXPECT_LT(r["tilt_deg"].get<double>(), 5.0) << robot;
    EXPECT_TRUE(r["imitation_error"].is_number()) << robot;
    const int g = EventIndex(r, "grasp_closed");
    ASSERT_GE(g, 0) << robot;
    EXPECT_EQ(r["events"][g]["hand"], grasp_frame.at(robot)) << robot;
    EXPECT_EQ(r["events"][g]["object"], "cup_red") << robot;
    // The imitation ran, optimised or (the answer later than the reach at --speed 0) the
    // collision-free primitive mean.
    const int im = EventIndex(r, "imitation");
    ASSERT_GE(im, 0) << robot;
    const std::string source = r["events"][im].value("source", "");
    EXPECT_TRUE(source == "optimised" || source == "primitive mean") << robot << ": " << source;

    EXPECT_EQ(Slurp(run.out + "/demos.csv"), Slurp(humanoid_demos)) << robot << ": not the humanoid's demonstrations";
    const json learnt = ReadJson(run.out + "/primitive.json");
    for (const char* k : {"mean", "covariance", "duration", "task"}) EXPECT_EQ(learnt[k], shipped[k]) << robot << ": " << k;

    // The robot's start posture and its locked joints (H1's legs) from the description.
    const json rec = ReadJson(run.out + "/record.json");
    const json& joints = rec["joints"];
    const json& first = rec["frames"].front()["q"];
    if (robot == "baxter") {
      const int e1 = static_cast<int>(std::find(joints.begin(), joints.end(), "left_e1") - joints.begin());
      ASSERT_LT(e1, static_cast<int>(joints.size()));
      EXPECT_NEAR(first[e1].get<double>(), 1.2, 0.02) << "Baxter's rest posture";
    } else {
      double moved = 0.0;
      int legs = 0;
      for (std::size_t i = 0; i < joints.size(); ++i) {
        const std::string j = joints[i];
        if (j.find("hip") == std::string::npos && j.find("knee") == std::string::npos && j.find("ankle") == std::string::npos)
          continue;
        ++legs;
        for (const json& f : rec["frames"]) moved = std::max(moved, std::abs(f["q_cmd"][i].get<double>() - first[i].get<double>()));
      }
      EXPECT_EQ(legs, 10);
      EXPECT_LT(moved, 1e-4) << "H1's legs are locked by its description";
    }
  }
}

// stack-obstacle on Baxter and on H1: the primitive mean collides by prediction, so the
// optimised movement runs; success, and the clearance to the obstacle kept in physics along the
// whole execution. Paced at real time: unpaced, whether the answer comes before the imitation
// starts depends on the machine's load, and a run that held for a late answer failed once on
// Baxter with an unplanned contact (see the closing note of this change).
TEST_F(RobotsExperimentTest, StackObstacleSucceedsOnBaxterAndH1) {
  StartServer("robots", 2,
              {"--robot", "baxter=" + Source("model/assets/robots/baxter.json"), "--robot",
               "h1=" + Source("model/assets/robots/h1.json")});
  std::map<std::string, Run> runs;
  for (const std::string robot : {"baxter", "h1"})
    runs[robot] = Experiment(robot, {"stack-obstacle", "--robot", Source("model/assets/robots/" + robot + ".json")}, 1.0);
  for (const auto& [robot, run] : runs) {
    Finish(run, 0);
    ASSERT_TRUE(std::filesystem::exists(run.out + "/report.json")) << robot;
    const json r = ReadJson(run.out + "/report.json");
    EXPECT_TRUE(r["success"].get<bool>()) << robot;
    EXPECT_LT(r["placement_error_m"].get<double>(), 0.01) << robot;
    ASSERT_TRUE(r["min_clearance_m"].is_number()) << robot;
    EXPECT_GT(r["min_clearance_m"].get<double>(), 0.0) << robot;
    const int im = EventIndex(r, "imitation");
    ASSERT_GE(im, 0) << robot;
    EXPECT_EQ(r["events"][im].value("source", ""), "optimised") << robot;
  }
}

// A description the experiment cannot run exits 2 before anything runs, naming the thing: no
// hand "left" for the chart, no head camera for perception, no scene of the experiment for the
// robot.
TEST_F(RobotsExperimentTest, WhatTheRobotLacksIsNamed) {
  json h1 = ReadJson(Source("model/assets/robots/h1.json"));
  for (json& h : h1["hands"]) h["name"] = h["name"].get<std::string>() == "left" ? "port" : "starboard";
  h1["name"] = "h1";
  const std::string handless = (dir_ / "h1_nautical.json").string();
  std::ofstream(handless) << h1.dump(1);
  const Run no_hand = Experiment("no_hand", {"stack", "--robot", handless});
  const Run no_camera = Experiment("no_camera", {"stack", "--robot", Source("model/assets/robots/h1.json"), "--perception"});
  const Run no_scene = Experiment("no_scene", {"rotate", "--robot", Source("model/assets/robots/baxter.json")});
  const Run no_file = Experiment("no_file", {"stack", "--robot", (dir_ / "absent.json").string()});
  EXPECT_NE(Finish(no_hand, 2).find("has no hand \"left\""), std::string::npos);
  EXPECT_NE(Finish(no_camera, 2).find("has no head camera"), std::string::npos);
  EXPECT_NE(Finish(no_scene, 2).find("baxter_rotate.json"), std::string::npos);
  EXPECT_NE(Finish(no_file, 2).find("absent.json"), std::string::npos);
}

// `motif execute` on H1 reaches by position and approach axis, as its description says: the
// reach ends on the grasp frame (it used to end 10.7 mm away, steering the whole orientation
// that a 4-DOF arm cannot set) and the run succeeds.
TEST_F(RobotsExperimentTest, ExecuteOnH1ReachesByPositionAndAxis) {
  const Run run = Start("h1_execute", {"execute", Source("service/requests/robots/h1_stack.json"), "--json"}, true);
  const json o = json::parse(Finish(run, 0));
  EXPECT_EQ(o["status"], "success") << o.value("message", "");
  EXPECT_LT(o["reach_error_m"].get<double>(), 0.005);
  EXPECT_LT(o["placement_error_m"].get<double>(), 0.01);
}

// Servers that share a domain (two experiments meet on one): a request for H1 goes to the one
// that serves H1, not to a less loaded one that serves the humanoid only (whose answer would be
// "unknown robot 'h1'": the experiment then stopped, holding).
TEST_F(RobotsExperimentTest, AnH1RequestGoesToAServerThatServesH1) {
  StartServer("a_humanoid_only", 2);
  StartServer("b_with_h1", 1, {"--robot", "h1=" + Source("model/assets/robots/h1.json")});
  dds::Client client(ClientOn(domain_));
  ASSERT_EQ(client.WaitForServers(2, Scaled(20.0)), 2);
  MovementRequest rq = LoadRequest(Source("service/requests/robots/h1_stack.json"));
  rq.solver.max_iterations = 3;
  for (int k = 0; k < 3; ++k) {
    const auto a = client.Wait(client.Submit(rq), Scaled(60.0));
    ASSERT_TRUE(a.has_value());
    EXPECT_EQ(a->server_id, "b_with_h1");
    EXPECT_NE(a->result.value("status", ""), "invalid input") << a->result.value("message", "");
  }
}

}  // namespace
}  // namespace motif::test
