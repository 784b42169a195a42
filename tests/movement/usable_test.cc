// A result means "usable" (issue 10): a result that does not keep the clearance is never
// "converged" and exits 1, saying which pair, when and by how much; solver logs never reach
// stdout (--json stays JSON with Ipopt print_level 5); a q0 whose hand does not hold L1 is an
// error naming the distance; per-group joint-limit margins name their joint.
#include "support/time_scale.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

namespace {

struct SolveRun {
  int status = -1;
  std::string out;
};

SolveRun Solve(const nlohmann::json& request, const std::string& args = "--json") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("motif_usable_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  static int counter = 0;
  const std::filesystem::path file = dir / ("request" + std::to_string(counter++) + ".json");
  std::ofstream(file) << request.dump();
  const std::string cmd = std::string(MOTIF_EXE) + " solve " + file.string() + " " + args + " 2>/dev/null";
  SolveRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int s = ::pclose(p);
  r.status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
  std::filesystem::remove(file);
  return r;
}

nlohmann::json Request(const std::string& name) {
  nlohmann::json j = nlohmann::json::parse(std::ifstream(std::string(MOTIF_SOURCE_DIR) + "/service/requests/" + name + ".json"));
  j["scene"] = std::string(MOTIF_SOURCE_DIR) + "/model/assets/scenes/" + name + ".json";
  j["primitive"] = std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack.primitive.json";
  j["solver"]["time_limit"] = motif::test::Scaled(j["solver"].value("time_limit", 30.0));  // support/time_scale.h
  return j;
}

TEST(Usable, ResultShortOfTheClearanceIsNotConverged) {
  nlohmann::json j = Request("stack_obstacle");
  j["clearance"] = 0.3;  // more than the obstacle leaves
  const SolveRun r = Solve(j, "--json --solver lbfgs");
  EXPECT_EQ(r.status, 1) << r.out.substr(0, 300);
  const nlohmann::json res = nlohmann::json::parse(r.out);
  EXPECT_EQ(res["status"], "clearance not held");
  EXPECT_EQ(res["check"]["held"], false);
  const std::string msg = res["message"];
  EXPECT_NE(msg.find("at t = "), std::string::npos) << msg;
  EXPECT_NE(msg.find("required 0.3 m"), std::string::npos) << msg;
  EXPECT_NE(msg.find(res["check"]["body_b"].get<std::string>()), std::string::npos) << msg;
}

TEST(Usable, JsonStaysJsonWithIpoptLogs) {
  // Solver logs go to stderr; an Ipopt printing option (refused by the backend, which names it)
  // still leaves a valid JSON result on stdout.
  nlohmann::json j = Request("stack_left");
  j["solver"]["options"]["print_level"] = "5";
  j["solver"]["max_iterations"] = 1;  // stack_left converges in 3
  const SolveRun r = Solve(j);
  nlohmann::json res;
  ASSERT_NO_THROW(res = nlohmann::json::parse(r.out)) << r.out.substr(0, 400);
  EXPECT_TRUE(r.status == 1 || r.status == 2) << r.status;
  if (r.status == 2) {
    EXPECT_NE(res["message"].get<std::string>().find("print_level"), std::string::npos) << res["message"];
  }
  // Ipopt's own output at its default print level does not reach stdout either.
  j["solver"]["options"].erase("print_level");
  const SolveRun plain = Solve(j);
  ASSERT_NO_THROW(res = nlohmann::json::parse(plain.out)) << plain.out.substr(0, 400);
  EXPECT_EQ(res["solver"], "ipopt");
  EXPECT_EQ(plain.status, 1);  // iteration limit
}

TEST(Usable, JointLimitMarginsPerGroupNameTheJoint) {
  nlohmann::json j = Request("stack_left");
  j["solver"]["max_iterations"] = 2;
  const SolveRun r = Solve(j, "--json --solver lbfgs");
  const nlohmann::json res = nlohmann::json::parse(r.out);
  for (const char* group : {"base", "torso", "head", "left_arm", "right_arm", "left_gripper", "right_gripper"}) {
    ASSERT_TRUE(res["joint_limit_margins"].contains(group)) << group;
    EXPECT_TRUE(res["joint_limit_margins"][group].contains("joint")) << group;
  }
  EXPECT_EQ(res["joint_limit_margins"]["left_arm"]["joint"].get<std::string>().rfind("left_", 0), 0u);
}

TEST(Usable, StartWithTheHandAwayFromTheCupIsAnError) {
  nlohmann::json j = Request("stack_left");
  j["q0"] = {{"left_elbow", -0.5}};
  const SolveRun r = Solve(j);
  EXPECT_EQ(r.status, 2) << r.out.substr(0, 300);
  const std::string msg = nlohmann::json::parse(r.out)["message"];
  EXPECT_NE(msg.find("m from the grasp frame of 'cup_red'"), std::string::npos) << msg;
}

}  // namespace
