// Optimised movements executed in the Bullet world in closed loop (service/execute.h): the
// shipped requests succeed in physics, the obstacle is avoided only with the optimisation, a
// moved L2 is followed, runs are repeatable, and the command line keeps its interface.
#include "service/execute.h"

#include "model/error.h"
#include "service/movement_request.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

namespace motif {
namespace {

std::string RequestPath(const std::string& name) {
  return std::string(MOTIF_SOURCE_DIR) + "/service/requests/" + name + ".json";
}

nlohmann::json Solve(const MovementRequest& request, Eigen::MatrixXd* vias) {
  auto session = BuildSession(request);
  nlohmann::json result = SolveRequest(*session);
  *vias = ViaPointsFromResult(*session, result);
  return result;
}

bool TouchedObstacle(const nlohmann::json& outcome) {
  for (const auto& u : outcome["unplanned_contacts"])
    if (u["what"] == "contact" && (u["a"] == "obstacle" || u["b"] == "obstacle")) return true;
  return false;
}

// Every shipped request, optimised and executed: placed within 1 cm and 5°, nothing touched or
// knocked over (bimanual_stack with L2 held in the right hand, then put down, service/execute.h).
class ShippedExecution : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedExecution, SucceedsInPhysics) {
  const MovementRequest request = LoadRequest(RequestPath(GetParam()));
  Eigen::MatrixXd vias;
  const nlohmann::json result = Solve(request, &vias);
  const nlohmann::json outcome = ExecuteRequest(request, vias);
  EXPECT_TRUE(outcome["success"].get<bool>()) << outcome.dump(1);
  EXPECT_LE(outcome["placement_error_m"].get<double>(), 0.01);
  EXPECT_LE(outcome["tilt_deg"].get<double>(), 5.0);
  EXPECT_TRUE(outcome["unplanned_contacts"].empty()) << outcome["unplanned_contacts"].dump();
  EXPECT_GT(outcome["joint_limit_margin"].get<double>(), -1e-3);
  EXPECT_LT(outcome["max_tracking_error_rad"].get<double>(), 0.2);
  EXPECT_GT(outcome["sim_time_s"].get<double>(), request.duration + 2.5);
  if (GetParam() == "stack_obstacle") {
    // Physical clearance along the executed path, by Bullet's closest-point queries.
    ASSERT_TRUE(outcome["min_clearance_m"].is_number());
    EXPECT_GE(outcome["min_clearance_m"].get<double>(), 0.0);
    EXPECT_FALSE(TouchedObstacle(outcome));
  }
}
INSTANTIATE_TEST_SUITE_P(Requests, ShippedExecution, ::testing::Values("stack_left", "stack_obstacle", "rotate_box", "bimanual_stack"),
                         [](const auto& param_info) { return param_info.param; });

// The bimanual sequence puts L2, held in the right hand, back upright where it was picked up
// before both cups are released (the paper's bimanual experiment).
TEST(Execute, BimanualPutsL2DownBeforeTheRelease) {
  const MovementRequest request = LoadRequest(RequestPath("bimanual_stack"));
  nlohmann::json record;
  const nlohmann::json outcome = ExecuteRequest(request, MeanViaPoints(*BuildSession(request)), {}, &record);
  std::vector<std::string> phases;
  for (const auto& p : outcome["phases"]) phases.push_back(p["name"]);
  EXPECT_EQ(phases, (std::vector<std::string>{"approach", "reach", "imitate", "place", "retract", "settle"}));
  const auto& start = record["frames"][0]["objects"];
  const auto& objects = record["objects"];
  const int blue = static_cast<int>(std::find(objects.begin(), objects.end(), "cup_blue") - objects.begin());
  ASSERT_LT(blue, static_cast<int>(objects.size()));
  const auto& x0 = start[blue];
  const auto& x1 = outcome["final_object_poses"]["cup_blue"]["xyz"];
  const auto& q1 = outcome["final_object_poses"]["cup_blue"]["quat"];
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(x1[i].get<double>(), x0[i].get<double>(), 0.01) << "cup_blue axis " << i;
  // Upright: the z axis of the quaternion (w, x, y, z) stays vertical within 5°.
  const double x = q1[1], y = q1[2];
  const double zz = 1.0 - 2.0 * (x * x + y * y);
  EXPECT_GT(zz, std::cos(5.0 * M_PI / 180.0));
  // The place phase ends with both cups still held; the release follows it.
  double place_end = 0.0, release = -1.0;
  for (const auto& p : outcome["phases"])
    if (p["name"] == "place") place_end = p["end"];
  for (const auto& e : record["events"])
    if (e["type"] == "release" && e["object"] == "cup_blue") release = e["t"];
  EXPECT_NEAR(release, place_end, 1e-9);
}

TEST(Execute, WithoutOptimisationTheCupTouchesTheObstacle) {
  const MovementRequest request = LoadRequest(RequestPath("stack_obstacle"));
  const nlohmann::json outcome = ExecuteRequest(request, MeanViaPoints(*BuildSession(request)));
  EXPECT_FALSE(outcome["success"].get<bool>());
  EXPECT_TRUE(TouchedObstacle(outcome)) << outcome["unplanned_contacts"].dump();
  EXPECT_LT(outcome["min_clearance_m"].get<double>(), 1e-3);
}

// L2 is pushed 5 cm (away from the robot and sideways) during the approach; the tasks on L2
// read its pose from physics every control step, so the stack lands on the new position.
TEST(Execute, FollowsAMovedL2) {
  const MovementRequest request = LoadRequest(RequestPath("stack_left"));
  ExecuteOptions options;
  const Vec3 offset(0.03, -0.04, 0.0);
  options.perturbations.push_back({1.0, "cup_blue", offset});
  nlohmann::json record;
  const nlohmann::json outcome = ExecuteRequest(request, MeanViaPoints(*BuildSession(request)), options, &record);
  EXPECT_TRUE(outcome["success"].get<bool>()) << outcome.dump(1);
  const auto& blue = outcome["final_object_poses"]["cup_blue"]["xyz"];
  const auto& red = outcome["final_object_poses"]["cup_red"]["xyz"];
  // cup_blue starts at (0.44, -0.02, 0.75) in stack_left.json.
  EXPECT_NEAR(blue[0].get<double>(), 0.44 + offset.x(), 0.01);
  EXPECT_NEAR(blue[1].get<double>(), -0.02 + offset.y(), 0.01);
  EXPECT_NEAR(red[0].get<double>(), blue[0].get<double>(), 0.01);
  EXPECT_NEAR(red[1].get<double>(), blue[1].get<double>(), 0.01);
  EXPECT_NEAR(red[2].get<double>(), blue[2].get<double>() + 0.12, 0.01);
}

TEST(Execute, TwoRunsGiveIdenticalOutcomes) {
  const MovementRequest request = LoadRequest(RequestPath("stack_left"));
  const Eigen::MatrixXd vias = MeanViaPoints(*BuildSession(request));
  nlohmann::json a = ExecuteRequest(request, vias), b = ExecuteRequest(request, vias);
  for (const char* k : {"wall_time_s", "real_time_factor", "cpu_time_s", "cpu_real_time_factor"}) {
    a.erase(k);
    b.erase(k);
  }
  EXPECT_EQ(a, b);
}

TEST(Execute, BadViaPoints) {
  const MovementRequest request = LoadRequest(RequestPath("stack_left"));
  auto session = BuildSession(request);
  EXPECT_THROW(ExecuteRequest(request, Eigen::MatrixXd::Zero(2, 2)), InputError);
  Eigen::MatrixXd vias = MeanViaPoints(*session);
  vias(0, 0) = NAN;
  EXPECT_THROW(ExecuteRequest(request, vias), InputError);
  EXPECT_THROW(ViaPointsFromResult(*session, nlohmann::json::object()), InputError);
  nlohmann::json wrong{{"viapoints", {{"components", {"x"}}, {"values", nlohmann::json::array()}}}};
  EXPECT_THROW(ViaPointsFromResult(*session, wrong), InputError);
}

// ---- the command line

int RunMotif(const std::string& args, std::string* out = nullptr) {
  const std::string path = (std::filesystem::temp_directory_path() / ("motif_execute_test_" + std::to_string(getpid()))).string();
  const int rc = std::system((std::string(MOTIF_EXE) + " " + args + " > " + path + " 2>&1").c_str());
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  if (out) *out = ss.str();
  std::filesystem::remove(path);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(ExecuteCli, JsonRecordAndPlot) {
  const auto dir = std::filesystem::temp_directory_path() / ("motif_execute_cli_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string record = (dir / "record.json").string(), plot = (dir / "plot.svg").string();
  std::string out;
  ASSERT_EQ(RunMotif("execute " + RequestPath("stack_left") + " --mean --json --record " + record + " --plot " + plot, &out), 0)
      << out;
  const nlohmann::json o = nlohmann::json::parse(out);
  for (const char* k : {"success", "final_object_poses", "placement_error_m", "tilt_deg", "min_clearance_m",
                        "unplanned_contacts", "max_tracking_error_rad", "joint_limit_margin", "sim_time_s",
                        "wall_time_s", "real_time_factor"})
    EXPECT_TRUE(o.contains(k)) << k;
  EXPECT_TRUE(o["success"].get<bool>());
  std::ifstream in(record);
  const nlohmann::json r = nlohmann::json::parse(in);
  EXPECT_EQ(r["format"], "motif-execution-record");
  EXPECT_EQ(r["version"], 1);
  ASSERT_FALSE(r["frames"].empty());
  const auto& f = r["frames"].back();
  EXPECT_EQ(f["q"].size(), r["joints"].size());
  EXPECT_EQ(f["objects"].size(), r["objects"].size());
  EXPECT_EQ(f["objects"][0].size(), 7u);
  bool grasp = false, release = false, contact = false;
  for (const auto& e : r["events"]) {
    grasp |= e["type"] == "grasp";
    release |= e["type"] == "release";
    contact |= e["type"] == "begin";
  }
  EXPECT_TRUE(grasp && release && contact);
  EXPECT_NEAR(f["t"].get<double>(), o["sim_time_s"].get<double>(), 1e-9);
  EXPECT_GT(std::filesystem::file_size(plot), 1000u);
  std::filesystem::remove_all(dir);
}

TEST(ExecuteCli, BadInputExitsTwo) {
  std::string out;
  EXPECT_EQ(RunMotif("execute /nonexistent/request.json", &out), 2) << out;
  EXPECT_NE(out.find("nonexistent"), std::string::npos) << out;
  EXPECT_EQ(RunMotif("execute " + RequestPath("stack_left") + " --result /nonexistent/result.json", &out), 2) << out;
  EXPECT_NE(out.find("--result"), std::string::npos) << out;
  // A result of another request: its via-point components do not match.
  const auto dir = std::filesystem::temp_directory_path() / ("motif_execute_bad_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string bad = (dir / "bad.json").string();
  std::ofstream(bad) << R"({"viapoints": {"components": ["a"], "values": [[1]]}})";
  EXPECT_EQ(RunMotif("execute " + RequestPath("stack_left") + " --result " + bad + " --json", &out), 2) << out;
  EXPECT_NE(out.find("components"), std::string::npos) << out;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace motif
