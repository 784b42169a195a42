// motif demos and motif learn, run as the user runs them: outputs, determinism, exit status 2
// with a message naming the line or the name for bad input.
#include "model/scene.h"
#include "solver/learning/primitive.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace motif::learning {
namespace {

namespace fs = std::filesystem;

struct RunResult {
  int status = -1;
  std::string output;  // stdout and stderr
};

RunResult Motif(const std::string& args) {
  RunResult r;
  const std::string command = std::string(MOTIF_EXE) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), pipe)) r.output += buf.data();
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class LearnCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("motif_learning_cli_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string Scene(const std::string& name) { return SceneDirectory() + "/" + name + ".json"; }
  static std::string Data(const std::string& name) { return std::string(MOTIF_TEST_DATA_DIR) + "/learning/" + name; }
  fs::path dir_;
};

TEST_F(LearnCli, DemosThenLearnWritesPrimitiveAndPlot) {
  const std::string demos = "demos --scene " + Scene("stack_left") +
                            " --task stack --l1 cup_red --l2 cup_blue --count 8 --seed 4 -o ";
  const RunResult a = Motif(demos + Path("a.csv"));
  ASSERT_EQ(a.status, 0) << a.output;
  const RunResult b = Motif(demos + Path("b.csv"));
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_EQ(Read(Path("a.csv")), Read(Path("b.csv")));  // deterministic for a seed
  EXPECT_EQ(Read(Path("a.csv")).rfind("demo,t,object,px,py,pz,qw,qx,qy,qz\n", 0), 0u);

  const RunResult learn = Motif("learn " + Path("a.csv") + " --l1 cup_red --l2 cup_blue --steps 80 --plot " +
                          Path("stack.svg") + " -o " + Path("stack.json"));
  ASSERT_EQ(learn.status, 0) << learn.output;
  const Primitive p = LoadPrimitive(Path("stack.json"));
  EXPECT_EQ(p.name, "stack");
  EXPECT_EQ(p.demos, 8);
  EXPECT_EQ(p.steps(), 80);
  EXPECT_EQ(p.dim(), 3);
  EXPECT_EQ(p.task.l1, "cup_red");
  EXPECT_EQ(p.task.l2, "cup_blue");
  EXPECT_LT((p.mean.bottomRows<1>().transpose() - Eigen::Vector3d(0, 0, 0.12)).norm(), 0.006);
  const std::string svg = Read(Path("stack.svg"));
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("mu +/- 2 sigma"), std::string::npos);
}

TEST_F(LearnCli, RotateDemosGiveAPolarPrimitive) {
  ASSERT_EQ(Motif("demos --scene " + Scene("rotate_box") +
                  " --task rotate --l1 cylinder_green --l2 box_yellow --count 6 --seed 2 -o " + Path("r.csv"))
                .status,
            0);
  const RunResult learn = Motif("learn " + Path("r.csv") + " --l1 cylinder_green --l2 box_yellow -o " + Path("r.json"));
  ASSERT_EQ(learn.status, 0) << learn.output;
  const Primitive p = LoadPrimitive(Path("r.json"));
  EXPECT_TRUE(p.task.polar);
  EXPECT_EQ(p.task.AxisName(), "z");
  EXPECT_NEAR(p.mean(p.steps() - 1, 3), M_PI / 2, 0.02);
  // Forcing the position-only task space works too.
  ASSERT_EQ(Motif("learn " + Path("r.csv") + " --l1 cylinder_green --l2 box_yellow --polar off -o " + Path("p.json"))
                .status,
            0);
  EXPECT_EQ(LoadPrimitive(Path("p.json")).dim(), 3);
}

TEST_F(LearnCli, ContinuousRecordingIsSegmented) {
  ASSERT_EQ(Motif("demos --scene " + Scene("stack_left") +
                  " --l1 cup_red --l2 cup_blue --count 4 --seed 9 --continuous -o " + Path("rec.csv"))
                .status,
            0);
  EXPECT_EQ(Read(Path("rec.csv")).rfind("t,object,", 0), 0u);  // no demo column
  const RunResult learn = Motif("learn " + Path("rec.csv") + " --l1 cup_red --l2 cup_blue -o " + Path("rec.json"));
  ASSERT_EQ(learn.status, 0) << learn.output;
  EXPECT_NE(learn.output.find("segmented"), std::string::npos) << learn.output;
  EXPECT_EQ(LoadPrimitive(Path("rec.json")).demos, 4);
}

TEST_F(LearnCli, BadInputExitsWithStatus2AndNamesTheProblem) {
  const std::string learn = "learn --l1 cup_red --l2 cup_blue -o " + Path("x.json") + " ";
  struct Case {
    std::string args, expected;
  };
  ASSERT_EQ(Motif("demos --scene " + Scene("stack_left") + " --l1 cup_red --l2 cup_blue --count 1 -o " +
                  Path("one.csv"))
                .status,
            0);
  ASSERT_EQ(Motif("demos --scene " + Scene("stack_left") + " --l1 cup_red --l2 cup_blue --count 3 -o " +
                  Path("three.csv"))
                .status,
            0);
  const std::vector<Case> cases = {
      {learn + Data("missing_column.csv"), "missing_column.csv:1: missing column 'qw'"},
      {learn + Data("nan.csv"), "nan.csv:4: column 'px'"},
      {learn + Data("non_unit_quaternion.csv"), "non_unit_quaternion.csv:5: quaternion"},
      {learn + Data("time_backwards.csv"), "time_backwards.csv:6: time goes backwards"},
      {learn + Path("one.csv"), "learning needs at least 2 demonstrations"},
      {learn + Path("missing.csv"), "cannot open"},
      {"learn " + Path("three.csv") + " --l1 cup_green --l2 cup_blue -o " + Path("x.json"), "unknown object 'cup_green'"},
      {"learn " + Path("three.csv") + " --l1 cup_red --l2 cup_blue --plot " + Path("x.png") + " -o " + Path("x.json"),
       "--plot"},
      {"learn " + Path("three.csv") + " --l1 cup_red --l2 cup_blue --steps 1 -o " + Path("x.json"), "--steps"},
      {"demos --scene " + Scene("stack_left") + " --l1 cup_green --l2 cup_blue -o " + Path("d.csv"),
       "unknown object 'cup_green'"},
      {"demos --scene " + Scene("stack_left") + " --task pour --l1 cup_red --l2 cup_blue -o " + Path("d.csv"),
       "unknown task 'pour'"},
      {"demos --scene " + Path("no_scene.json") + " --l1 cup_red --l2 cup_blue -o " + Path("d.csv"), "no_scene.json"},
  };
  for (const Case& c : cases) {
    const RunResult r = Motif(c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.args << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(Path("x.json")));
}

}  // namespace
}  // namespace motif::learning
