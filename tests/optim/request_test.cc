// Bad requests: `motif solve` answers status "invalid input" with a message that names the
// field, and exits with status 2; a good request converges with exit status 0.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sys/wait.h>

namespace {

struct SolveRun {
  int status = -1;
  std::string out;
};

SolveRun Solve(const std::string& request_text, const std::string& extra_args = "") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("motif_request_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  static int counter = 0;
  const std::filesystem::path file = dir / ("request" + std::to_string(counter++) + ".json");
  std::ofstream(file) << request_text;
  const std::string cmd = std::string(MOTIF_EXE) + " solve " + file.string() + " --json " + extra_args + " 2>/dev/null";
  SolveRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int s = ::pclose(p);
  r.status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
  return r;
}

// A valid request (absolute paths) with one field replaced or added.
std::string Request(const std::string& key = "", const std::string& value = "") {
  nlohmann::json j = nlohmann::json::parse(
      std::ifstream(std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack_left.json"));
  j["scene"] = std::string(MOTIF_SOURCE_DIR) + "/model/assets/scenes/stack_left.json";
  j["primitive"] = std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack.primitive.json";
  std::string text = j.dump();
  if (!key.empty()) {
    text.pop_back();  // remove the closing brace, append the field raw (it may be invalid JSON)
    text += ", \"" + key + "\": " + value + "}";
  }
  return text;
}

void ExpectInvalid(const SolveRun& r, const std::string& must_mention) {
  EXPECT_EQ(r.status, 2) << r.out;
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
  EXPECT_EQ(j["status"], "invalid input");
  EXPECT_NE(j["message"].get<std::string>().find(must_mention), std::string::npos)
      << "message '" << j["message"].get<std::string>() << "' should name '" << must_mention << "'";
}

TEST(Request, UnknownFieldIsNamed) { ExpectInvalid(Solve(Request("weightz", "{}")), "weightz"); }

TEST(Request, WrongTypeIsNamed) {
  nlohmann::json j = nlohmann::json::parse(Request());
  j["weights"]["collision"] = "high";
  ExpectInvalid(Solve(j.dump()), "collision");
}

TEST(Request, NaNIsRejectedWithTheFileNamed) {
  // JSON has no NaN; the parser's error names the file and the position.
  // (A key the base request lacks: a repeated key is refused before the value is read.)
  const SolveRun r = Solve(Request("duration", "NaN"));
  ExpectInvalid(r, "malformed JSON");
}

TEST(Request, UnknownSolverJointAndBodyAreNamed) {
  nlohmann::json j = nlohmann::json::parse(Request());
  j["solver"]["name"] = "snopt";
  ExpectInvalid(Solve(j.dump()), "snopt");
  j = nlohmann::json::parse(Request());
  j["q0"] = {{"left_knee", 0.3}};
  ExpectInvalid(Solve(j.dump()), "left_knee");
  j = nlohmann::json::parse(Request());
  j["hand"] = "third_hand";
  ExpectInvalid(Solve(j.dump()), "third_hand");
  j = nlohmann::json::parse(Request());
  j["attach"] = {{"no_such_cup", "left_grasp"}};
  ExpectInvalid(Solve(j.dump()), "no_such_cup");
}

TEST(Request, OutOfRangeValuesAreNamed) {
  nlohmann::json j = nlohmann::json::parse(Request());
  j["viapoints"] = 0;
  ExpectInvalid(Solve(j.dump()), "viapoints");
  j = nlohmann::json::parse(Request());
  j["dt"] = -0.01;
  ExpectInvalid(Solve(j.dump()), "dt");
  j = nlohmann::json::parse(Request());
  j["q0"] = {{"left_elbow", 5.0}};
  ExpectInvalid(Solve(j.dump()), "left_elbow");
}

TEST(Request, MissingFilesAndFieldsAreNamed) {
  nlohmann::json j = nlohmann::json::parse(Request());
  j.erase("primitive");
  ExpectInvalid(Solve(j.dump()), "primitive");
  j = nlohmann::json::parse(Request());
  j["scene"] = "/nonexistent/scene.json";
  ExpectInvalid(Solve(j.dump()), "/nonexistent/scene.json");
}

TEST(Request, EffectiveDurationIsChecked) {
  // Without "duration" the primitive's is used: it is checked too (1e-9 s would give no step).
  nlohmann::json j = nlohmann::json::parse(Request());
  nlohmann::json p = nlohmann::json::parse(std::ifstream(std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack.primitive.json"));
  p["duration"] = 1e-9;
  j["primitive"] = p;
  ExpectInvalid(Solve(j.dump()), "duration");
  p["duration"] = 3.0;     // a valid primitive again (its own range is checked when it is read)
  j["primitive"] = p;
  j["duration"] = 0.004;  // given: in range, but less than one step of dt = 0.01
  ExpectInvalid(Solve(j.dump()), "no rollout step");
}

TEST(Request, WideIntegersAreRangeCheckedNotNarrowed) {
  // 2^63 would wrap to -2^63, 2^32 + 100 to 100.
  ExpectInvalid(Solve(Request("seed", "9223372036854775808")), "seed");
  nlohmann::json j = nlohmann::json::parse(Request());
  j["solver"]["max_iterations"] = 4294967396ULL;
  ExpectInvalid(Solve(j.dump()), "max_iterations");
  j = nlohmann::json::parse(Request());
  j["viapoints"] = 4294967300ULL;
  ExpectInvalid(Solve(j.dump()), "viapoints");
  j = nlohmann::json::parse(Request());
  nlohmann::json p = nlohmann::json::parse(std::ifstream(std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack.primitive.json"));
  p["steps"] = 4294967396ULL;
  j["primitive"] = p;
  ExpectInvalid(Solve(j.dump()), "steps");
  // The extremes of a 64-bit seed are fine and come back unchanged.
  j = nlohmann::json::parse(Request());
  j["seed"] = std::numeric_limits<long long>::min();
  j["solver"]["max_iterations"] = 1;
  const SolveRun r = Solve(j.dump());
  EXPECT_EQ(nlohmann::json::parse(r.out)["seed"].get<long long>(), std::numeric_limits<long long>::min()) << r.out.substr(0, 200);
}

TEST(Request, EmptySolverOptionIsAnError) { ExpectInvalid(Solve(Request(), "--solver ''"), "--solver"); }

// --time-limit overrides the request's solver.time_limit, in the request's own range.
TEST(Request, TimeLimitOptionIsCheckedAndOverridesTheRequest) {
  ExpectInvalid(Solve(Request(), "--time-limit -1"), "--time-limit");
  ExpectInvalid(Solve(Request(), "--time-limit 1e6"), "--time-limit");
  // 1 ms cannot finish a solve that takes about half a second: the override is what stops it.
  nlohmann::json j = nlohmann::json::parse(Request());
  j["solver"]["name"] = "ipopt";
  j["solver"]["time_limit"] = 600;
  const SolveRun r = Solve(j.dump(), "--time-limit 0.001");
  EXPECT_EQ(r.status, 1) << r.out.substr(0, 300);
  EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "time limit") << r.out.substr(0, 300);
}

TEST(Request, GoodRequestConvergesWithExitZero) {
  const SolveRun r = Solve(Request(), "--solver lbfgs");
  EXPECT_EQ(r.status, 0) << r.out.substr(0, 300);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "converged");
  for (const char* field : {"message", "cost", "viapoints", "trajectory", "task_trajectory", "min_clearance",
                            "joint_limit_margin", "stats"})
    EXPECT_TRUE(j.contains(field)) << field;
  for (const char* field : {"iterations", "evaluations", "gradient_evaluations", "wall_time_s"})
    EXPECT_TRUE(j["stats"].contains(field)) << field;
  for (const char* term : {"total", "imitation", "collision", "joint_limits", "final_target", "smoothness"})
    EXPECT_TRUE(j["cost"].contains(term)) << term;
}

TEST(Request, IterationLimitExitsWithOne) {
  nlohmann::json j = nlohmann::json::parse(Request());
  j["solver"]["max_iterations"] = 2;
  const SolveRun r = Solve(j.dump());
  EXPECT_EQ(r.status, 1) << r.out.substr(0, 300);
  EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "iteration limit");
}

}  // namespace
