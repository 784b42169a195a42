// `motif kin` (the built executable) against the independent reference kinematics in
// ../shared/robots/<robot>/reference/<robot>.json (Orocos KDL, cross-checked with DART):
// every configuration, the pose of every listed link, the Jacobian of every Jacobian link,
// and the column order. Also the command's exit status and messages on bad input.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kTol = 1e-9;

struct RunResult {
  int status = -1;  // exit status, or -1 if the process did not exit normally
  std::string out, err;
};

std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A scratch directory unique to this process and test (ctest runs tests in parallel).
fs::path ScratchDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string("motif_kin_") + info->test_suite_name() + "_" + info->name() + "_" +
                     std::to_string(::getpid());
  for (char& c : name)
    if (c == '/') c = '_';
  const fs::path dir = fs::temp_directory_path() / name;
  fs::create_directories(dir);
  return dir;
}

// Runs `motif <args...>` and captures its exit status, stdout and stderr.
RunResult RunMotif(const std::vector<std::string>& args) {
  const fs::path dir = ScratchDir();
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  std::string cmd = ShellQuote(MOTIF_EXE);
  for (const std::string& a : args) cmd.append(" ").append(ShellQuote(a));
  cmd.append(" >").append(ShellQuote(out.string())).append(" 2>").append(ShellQuote(err.string()));
  const int raw = std::system(cmd.c_str());
  RunResult r;
  r.status = (raw != -1 && WIFEXITED(raw)) ? WEXITSTATUS(raw) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  fs::remove(out);
  fs::remove(err);
  std::error_code ec;
  fs::remove(dir, ec);  // only if empty: a caller's input file may still be in it
  return r;
}

std::string Join(const std::vector<std::string>& items, const std::string& sep = ",") {
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i) s += (i ? sep : "") + items[i];
  return s;
}

std::string FormatDouble(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

struct RobotCase {
  const char* id;    // folder and reference file stem
  const char* urdf;  // file in the folder
};

// Test names show the robot, not the bytes of the struct.
void PrintTo(const RobotCase& c, std::ostream* os) { *os << c.id; }

fs::path RobotDir(const RobotCase& c) { return fs::path(MOTIF_SHARED_DIR) / "robots" / c.id; }

class KinReferenceTest : public ::testing::TestWithParam<RobotCase> {};

// Largest absolute difference between two equally shaped numeric JSON arrays (nested to any
// depth); reports a shape mismatch as a test failure and +inf.
double MaxAbsDiff(const json& got, const json& want, const std::string& what) {
  if (want.is_number()) {
    if (!got.is_number()) {
      ADD_FAILURE() << what << ": expected a number, got " << got.dump();
      return INFINITY;
    }
    return std::abs(got.get<double>() - want.get<double>());
  }
  if (!got.is_array() || !want.is_array() || got.size() != want.size()) {
    ADD_FAILURE() << what << ": shape differs: got " << got.dump() << ", expected " << want.dump();
    return INFINITY;
  }
  double worst = 0.0;
  for (std::size_t i = 0; i < want.size(); ++i)
    worst = std::max(worst, MaxAbsDiff(got[i], want[i], what + "[" + std::to_string(i) + "]"));
  return worst;
}

TEST_P(KinReferenceTest, MatchesEveryConfigurationLinkAndJacobian) {
  const RobotCase& c = GetParam();
  const fs::path urdf = RobotDir(c) / c.urdf;
  const fs::path ref_path = RobotDir(c) / "reference" / (std::string(c.id) + ".json");
  ASSERT_TRUE(fs::exists(urdf)) << urdf;
  ASSERT_TRUE(fs::exists(ref_path)) << ref_path;
  const json ref = json::parse(ReadFile(ref_path));
  const auto joint_order = ref.at("joint_order").get<std::vector<std::string>>();
  const auto links = ref.at("links").get<std::vector<std::string>>();
  const auto jac_links = ref.at("jacobian_links").get<std::vector<std::string>>();
  ASSERT_FALSE(joint_order.empty());
  ASSERT_FALSE(links.empty());
  ASSERT_FALSE(ref.at("configs").empty());

  int checked_poses = 0, checked_jacobians = 0;
  for (const json& config : ref.at("configs")) {
    const std::string cname = config.at("name");
    SCOPED_TRACE(std::string(c.id) + " configuration " + cname);
    const auto q = config.at("q").get<std::vector<double>>();
    ASSERT_EQ(q.size(), joint_order.size());
    // Every joint by name, so the result does not depend on either side's column order.
    std::vector<std::string> assignments;
    for (std::size_t i = 0; i < q.size(); ++i) assignments.push_back(joint_order[i] + "=" + FormatDouble(q[i]));

    const RunResult r = RunMotif({"kin", urdf.string(), "--json", "--links", Join(links), "--q", Join(assignments)});
    ASSERT_EQ(r.status, 0) << r.err;
    json got;
    ASSERT_NO_THROW(got = json::parse(r.out)) << r.out;
    ASSERT_TRUE(got.contains("joints") && got.contains("links")) << r.out;
    EXPECT_EQ(got.at("joints").get<std::vector<std::string>>(), joint_order);
    EXPECT_EQ(got.at("links").size(), links.size());

    const json& poses = config.at("link_poses");
    for (const std::string& link : links) {
      SCOPED_TRACE("link " + link);
      ASSERT_TRUE(got.at("links").contains(link));
      ASSERT_TRUE(poses.contains(link));
      const json& g = got.at("links").at(link);
      const json& w = poses.at(link);
      EXPECT_LE(MaxAbsDiff(g.at("position"), w.at("p"), link + " position"), kTol);
      EXPECT_LE(MaxAbsDiff(g.at("rotation"), w.at("R"), link + " rotation"), kTol);
      // Every link's Jacobian is 6 × N even when the reference does not list it.
      ASSERT_EQ(g.at("jacobian").size(), 6u);
      for (const json& row : g.at("jacobian")) EXPECT_EQ(row.size(), joint_order.size());
      ++checked_poses;
    }
    const json& jacs = config.at("jacobians");
    for (const std::string& link : jac_links) {
      SCOPED_TRACE("Jacobian of " + link);
      ASSERT_TRUE(jacs.contains(link));
      ASSERT_TRUE(got.at("links").contains(link));
      EXPECT_LE(MaxAbsDiff(got.at("links").at(link).at("jacobian"), jacs.at(link), link + " jacobian"), kTol);
      ++checked_jacobians;
    }
  }
  EXPECT_EQ(checked_poses, static_cast<int>(links.size() * ref.at("configs").size()));
  EXPECT_EQ(checked_jacobians, static_cast<int>(jac_links.size() * ref.at("configs").size()));
}

INSTANTIATE_TEST_SUITE_P(Robots, KinReferenceTest,
                         ::testing::Values(RobotCase{"baxter", "baxter.urdf"}, RobotCase{"panda", "panda.urdf"},
                                           RobotCase{"unitree_h1", "h1.urdf"}),
                         [](const ::testing::TestParamInfo<RobotCase>& p) { return std::string(p.param.id); });

// ---- bad input: exit status 2 and a message that names the culprit ----

fs::path BaxterUrdf() { return fs::path(MOTIF_SHARED_DIR) / "robots" / "baxter" / "baxter.urdf"; }

TEST(KinErrors, UnknownLinkExitsWithStatus2AndNamesIt) {
  const RunResult r = RunMotif({"kin", BaxterUrdf().string(), "--json", "--links", "left_hand,no_such_link"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("no_such_link"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(KinErrors, UnknownJointExitsWithStatus2AndNamesIt) {
  const RunResult r =
      RunMotif({"kin", BaxterUrdf().string(), "--json", "--links", "left_hand", "--q", "left_s0=0.1,no_such_joint=1"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("no_such_joint"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

// Writes `xml` to a scratch file, runs `motif kin` on it and expects status 2 with a message
// that names the file and contains `expected_words`.
void ExpectKinRejects(const std::string& file_name, const std::string& xml,
                      const std::vector<std::string>& expected_words) {
  const fs::path path = ScratchDir() / file_name;
  {
    std::ofstream out(path);
    out << xml;
  }
  const RunResult r = RunMotif({"kin", path.string(), "--json", "--links", "a"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(path.string()), std::string::npos) << "message does not name the file: " << r.err;
  for (const std::string& w : expected_words) EXPECT_NE(r.err.find(w), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  fs::remove(path);
  std::error_code ec;
  fs::remove(path.parent_path(), ec);
}

TEST(KinErrors, MissingFileIsNamed) {
  const fs::path path = ScratchDir() / "does_not_exist.urdf";
  const RunResult r = RunMotif({"kin", path.string(), "--links", "a"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(path.string()), std::string::npos) << r.err;
  std::error_code ec;
  fs::remove(path.parent_path(), ec);
}

TEST(KinErrors, MalformedXmlIsNamed) {
  ExpectKinRejects("malformed.urdf", R"(<robot name="bad"><link name="a"/><link name="b"></robot>)", {"XML"});
}

TEST(KinErrors, RevoluteJointWithoutLimitsIsNamed) {
  ExpectKinRejects("no_limits.urdf", R"(<robot name="bad">
  <link name="a"/><link name="b"/>
  <joint name="hinge_without_limit" type="revolute">
    <parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
  </joint>
</robot>)",
                   {"hinge_without_limit", "limit"});
}

TEST(KinErrors, CycleIsNamed) {
  // r is the root; a and b hang from each other.
  ExpectKinRejects("cycle.urdf", R"(<robot name="bad">
  <link name="r"/><link name="a"/><link name="b"/>
  <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>
</robot>)",
                   {"cycle"});
}

TEST(KinErrors, CycleWithoutRootIsNamed) {
  ExpectKinRejects("cycle_no_root.urdf", R"(<robot name="bad">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="bc" type="fixed"><parent link="b"/><child link="c"/></joint>
  <joint name="ca" type="fixed"><parent link="c"/><child link="a"/></joint>
</robot>)",
                   {"cycle"});
}

}  // namespace
