// motif view as the user runs it: the page for the shipped stack_obstacle result (offline,
// three.js inlined, the scene and paths in the right frames), folders, decimation, meshes,
// and exit status 2 with a message naming the problem for bad input.
#include "model/error.h"
#include "service/viewer/stl.h"
#include "service/viewer/view_data.h"
#include "tests/viewer/view_support.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <regex>

namespace motif::viewer::testing {
namespace {

using json = nlohmann::json;

Eigen::Isometry3d PoseAt(const json& track, int frame) {
  const int i = track.size() == 7 ? 0 : 7 * frame;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(track[i], track[i + 1], track[i + 2]);
  X.linear() = Eigen::Quaterniond(track[i + 3], track[i + 4], track[i + 5], track[i + 6]).normalized().toRotationMatrix();
  return X;
}

const json& BodyNamed(const json& data, const std::string& name) {
  for (const json& b : data["bodies"])
    if (b["name"] == name) return b;
  static const json none;
  ADD_FAILURE() << "no body " << name;
  return none;
}

class ViewCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    result_ = StackObstacleResult();
    dir_ = new TempDir("cli");
    const RunResult r = Motif("view " + result_ + " -o " + *dir_ / "page.html");
    output_ = r.output;
    status_ = r.status;
    page_ = Read(*dir_ / "page.html");
    data_ = PageData(page_);
  }
  static void TearDownTestSuite() { delete dir_; }

  static std::string result_, output_, page_;
  static int status_;
  static json data_;
  static TempDir* dir_;
};
std::string ViewCli::result_, ViewCli::output_, ViewCli::page_;
int ViewCli::status_ = -1;
json ViewCli::data_;
TempDir* ViewCli::dir_ = nullptr;

TEST_F(ViewCli, WritesOneSelfContainedPage) {
  ASSERT_EQ(status_, 0) << output_;
  EXPECT_NE(output_.find("KiB"), std::string::npos) << output_;
  EXPECT_EQ(page_.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(page_.find("REVISION=\"111\""), std::string::npos) << "three.js r111 is not inlined";
  EXPECT_NE(page_.find("THREE.OrbitControls"), std::string::npos);
  EXPECT_NE(page_.find("<title>motif view: stack_obstacle</title>"), std::string::npos);
  // Offline: nothing is loaded from anywhere (no src or href attributes, no fetches).
  EXPECT_FALSE(std::regex_search(page_, std::regex(R"((src|href)\s*=\s*["'])")));
  const std::string viewer_script = page_.substr(page_.find("id=\"motif-data\""));
  EXPECT_EQ(viewer_script.find("fetch("), std::string::npos);
  EXPECT_EQ(viewer_script.find("XMLHttpRequest"), std::string::npos);
  // Exactly the five script elements of the template, each closed once.
  std::size_t scripts = 0;
  for (auto at = page_.find("</script>"); at != std::string::npos; at = page_.find("</script>", at + 1)) ++scripts;
  EXPECT_EQ(scripts, 5u);
  ASSERT_TRUE(data_.is_object());
  EXPECT_EQ(data_["format"], "motif-view 1");
  EXPECT_EQ(data_["name"], "stack_obstacle");
}

TEST_F(ViewCli, SceneHasTheRobotAndEveryObjectWithItsRole) {
  ASSERT_TRUE(data_.is_object());
  const json result = json::parse(Read(result_));
  int robot_visuals = 0;
  for (const json& b : data_["bodies"])
    if (b["role"] == "robot") robot_visuals += static_cast<int>(b["visual"].size());
  const std::string urdf = Read(std::string(MOTIF_SOURCE_DIR) + "/model/assets/humanoid.urdf");
  int urdf_visuals = 0;
  for (auto at = urdf.find("<visual"); at != std::string::npos; at = urdf.find("<visual", at + 1)) ++urdf_visuals;
  EXPECT_EQ(robot_visuals, urdf_visuals);
  EXPECT_EQ(BodyNamed(data_, "cup_red")["slot"], "L1");
  EXPECT_EQ(BodyNamed(data_, "cup_red")["carried"], true);
  EXPECT_EQ(BodyNamed(data_, "cup_blue")["slot"], "L2");
  EXPECT_EQ(BodyNamed(data_, "cup_blue")["carried"], false);
  EXPECT_EQ(BodyNamed(data_, "obstacle")["role"], "obstacle");
  EXPECT_EQ(BodyNamed(data_, "table")["role"], "table");
  EXPECT_EQ(BodyNamed(data_, "table")["visual"].size(), 5u);
  for (const json& b : data_["bodies"]) EXPECT_FALSE(b["collision"].empty() && b["visual"].empty()) << b["name"];

  // Frames: decimated to 60 per second of movement, first and last kept.
  const auto& t = result["trajectory"]["t"];
  const double duration = t.back().get<double>() - t.front().get<double>();
  const auto& frames = data_["frames"]["t"];
  EXPECT_LE(frames.size(), static_cast<std::size_t>(std::floor(duration * 60) + 1));
  EXPECT_GE(frames.size(), static_cast<std::size_t>(std::floor(duration * 60) - 1));
  EXPECT_NEAR(frames.front().get<double>(), t.front().get<double>(), 1e-4);
  EXPECT_NEAR(frames.back().get<double>(), t.back().get<double>(), 1e-4);
  // The table, L2 and the obstacle stand still (one pose), the carried cup moves.
  const auto& poses = data_["frames"]["poses"];
  EXPECT_EQ(poses[BodyNamed(data_, "table")["track"].get<int>()].size(), 7u);
  EXPECT_EQ(poses[BodyNamed(data_, "cup_blue")["track"].get<int>()].size(), 7u);
  EXPECT_EQ(poses[BodyNamed(data_, "cup_red")["track"].get<int>()].size(), 7 * frames.size());
}

// The task path is drawn in L2's frame: L2's pose times the optimised x(t) is where the
// carried cup's frame is at t, and the path ends on top of L2.
TEST_F(ViewCli, TaskPathInL2FrameFollowsTheCarriedCup) {
  ASSERT_TRUE(data_.is_object());
  const json& task = data_["task"];
  ASSERT_TRUE(task.is_object());
  const json& l2 = data_["bodies"][task["frame"].get<int>()];
  EXPECT_EQ(l2["name"], "cup_blue");
  const json& poses = data_["frames"]["poses"];
  const json& l1_track = poses[BodyNamed(data_, "cup_red")["track"].get<int>()];
  const json& l2_track = poses[l2["track"].get<int>()];
  const json& frames = data_["frames"]["t"];
  std::size_t k = 0;
  double worst = 0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    while (k + 1 < task["t"].size() && task["t"][k + 1].get<double>() <= frames[f].get<double>() + 1e-9) ++k;
    ASSERT_NEAR(task["t"][k].get<double>(), frames[f].get<double>(), 1e-3);
    const Eigen::Vector3d x(task["x"][k][0], task["x"][k][1], task["x"][k][2]);
    const json& r = task["rotation"];
    const Eigen::Quaterniond q_2F(r[0].get<double>(), r[1].get<double>(), r[2].get<double>(), r[3].get<double>());
    const Eigen::Vector3d p_W = PoseAt(l2_track, static_cast<int>(f)) * (q_2F.normalized() * x);
    worst = std::max(worst, (p_W - PoseAt(l1_track, static_cast<int>(f)).translation()).norm());
  }
  EXPECT_LT(worst, 1e-3);
  // The cup moves by a good distance (so the check above is not vacuous).
  const double moved = (PoseAt(l1_track, 0).translation() -
                        PoseAt(l1_track, static_cast<int>(frames.size()) - 1).translation()).norm();
  EXPECT_GT(moved, 0.1);
  // Tube, initial path and via-points are there, sized like the result.
  EXPECT_EQ(task["mean"].size(), task["t"].size());
  EXPECT_EQ(task["std"].size(), task["t"].size());
  EXPECT_EQ(task["initial_x"].size(), task["t"].size());
  EXPECT_EQ(task["via"]["optimised"].size(), 4u);
  EXPECT_EQ(task["via"]["initial"].size(), 4u);
  for (const json& s : task["std"]) EXPECT_GT(s[0].get<double>() + s[1].get<double>() + s[2].get<double>(), 0.0);
  // The initial path differs from the optimised one (the obstacle makes the solver move it).
  double gap = 0;
  for (std::size_t i = 0; i < task["x"].size(); ++i)
    for (int c = 0; c < 3; ++c) gap = std::max(gap, std::abs(task["x"][i][c].get<double>() - task["initial_x"][i][c].get<double>()));
  EXPECT_GT(gap, 0.005);
  // Clearance over time, with the required value.
  const json& c = data_["clearance"];
  ASSERT_TRUE(c.is_object());
  EXPECT_EQ(c["values"].size(), c["t"].size());
  EXPECT_EQ(c["initial"].size(), c["t"].size());
  EXPECT_DOUBLE_EQ(c["required"].get<double>(), 0.02);
}

TEST_F(ViewCli, FolderWithOneResultGivesTheSamePage) {
  ASSERT_EQ(status_, 0) << output_;
  TempDir folder("folder");
  fs::copy_file(result_, folder / "result.json");
  Write(folder / "report.txt", "not json");
  const RunResult r = Motif("view " + folder.path().string() + " -o " + folder / "page.html");
  ASSERT_EQ(r.status, 0) << r.output;
  json a = PageData(Read(folder / "page.html")), b = data_;
  a.erase("source");
  b.erase("source");
  EXPECT_EQ(a, b);
}

TEST_F(ViewCli, MaxFramesDecimates) {
  TempDir d("frames");
  const RunResult r = Motif("view " + result_ + " --max-frames 20 -q -o " + d / "page.html");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output, "");
  const json data = PageData(Read(d / "page.html"));
  EXPECT_EQ(data["frames"]["t"].size(), 20u);
  EXPECT_EQ(data["decimation"]["frames"], 20);
}

TEST(DecimateTimes, EvenInTimeFirstAndLastKept) {
  std::vector<double> t;
  for (int i = 0; i <= 1000; ++i) t.push_back(0.01 * i);  // 10 s at 100 Hz
  const std::vector<int> a = DecimateTimes(t, 1500, 60);
  ASSERT_EQ(a.size(), 601u);
  EXPECT_EQ(a.front(), 0);
  EXPECT_EQ(a.back(), 1000);
  for (std::size_t k = 1; k < a.size(); ++k) EXPECT_GT(a[k], a[k - 1]);
  const std::vector<int> b = DecimateTimes(t, 11, 1e9);
  EXPECT_EQ(b, (std::vector<int>{0, 100, 200, 300, 400, 500, 600, 700, 800, 900, 1000}));
  EXPECT_EQ(DecimateTimes({0.0, 0.5}, 1500, 60), (std::vector<int>{0, 1}));
}

// ---- STL ----

std::string BinaryStl(const std::vector<float>& positions) {
  std::string s(80, ' ');
  const std::uint32_t n = static_cast<std::uint32_t>(positions.size() / 9);
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (std::uint32_t i = 0; i < n; ++i) {
    s.append(12, '\0');
    s.append(reinterpret_cast<const char*>(&positions[9 * i]), 36);
    s.append(2, '\0');
  }
  return s;
}

TEST(Stl, BinaryAndAsciiGiveTheSameTriangles) {
  const std::vector<float> tri{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 0, 1, 1};
  const TriangleMesh b = ParseStl(BinaryStl(tri), "b.stl");
  EXPECT_EQ(b.positions, tri);
  // A binary file whose header starts with "solid" is still binary.
  std::string tricky = BinaryStl(tri);
  tricky.replace(0, 5, "solid");
  EXPECT_EQ(ParseStl(tricky, "t.stl").positions, tri);
  const std::string ascii =
      "solid two\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n"
      "  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 1\n   vertex 1e0 0 1\n"
      "   vertex 0 1 1.0\n  endloop\n endfacet\nendsolid two\n";
  const TriangleMesh a = ParseStl(ascii, "a.stl");
  EXPECT_EQ(a.num_triangles(), 2);
  EXPECT_EQ(a.positions, tri);
}

TEST(Stl, MalformedFilesNameTheFileAndTheProblem) {
  const std::vector<float> tri{0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::string truncated = BinaryStl(tri);
  truncated.pop_back();
  auto message = [](const std::string& bytes) {
    try {
      ParseStl(bytes, "mesh.stl");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(truncated).find("mesh.stl: binary STL of 1 triangles should have 134 bytes, got 133"), std::string::npos)
      << message(truncated);
  EXPECT_NE(message("solid x\n facet\n outer loop\n vertex 0 0 nan\n").find("expected a finite number, got 'nan'"),
            std::string::npos);
  EXPECT_NE(message("solid x\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n endloop\n").find("expected 3 vertices, got 2"),
            std::string::npos);
  EXPECT_NE(message("solid x\nendsolid x\n").find("no triangles"), std::string::npos);
  std::vector<float> bad = tri;
  bad[4] = std::numeric_limits<float>::infinity();
  EXPECT_NE(message(BinaryStl(bad)).find("triangle 0: expected finite vertex coordinates"), std::string::npos);
  EXPECT_NE(message("abc").find("expected an STL file"), std::string::npos);
  EXPECT_THROW(LoadStl("/nonexistent/mesh.stl"), InputError);
}

TEST(Stl, ReadsTheReferenceRobotsMeshes) {
  const fs::path dir = fs::path(MOTIF_SHARED_DIR) / "robots/panda/meshes/collision";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " not present";
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".stl") continue;
    const TriangleMesh m = LoadStl(e.path().string());
    EXPECT_GT(m.num_triangles(), 10) << e.path();
    ++files;
  }
  EXPECT_GT(files, 0);
}

// A robot whose head is drawn from an STL file: the page carries the mesh's triangles.
TEST_F(ViewCli, StlVisualMeshesAreInlined) {
  TempDir d("mesh");
  std::vector<float> tri;
  const float c[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1}, {-1, -1, 1}, {1, -1, 1}, {1, 1, 1}, {-1, 1, 1}};
  const int faces[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                            {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  for (const auto& f : faces)
    for (int v : f) tri.insert(tri.end(), c[v], c[v] + 3);
  Write(d / "cube.stl", BinaryStl(tri));
  std::string urdf = Read(std::string(MOTIF_SOURCE_DIR) + "/model/assets/humanoid.urdf");
  // The first <visual> geometry (whatever link it is) becomes the cube.
  const auto v = urdf.find("<visual");
  const auto g0 = urdf.find("<geometry>", v), g1 = urdf.find("</geometry>", v);
  ASSERT_NE(g0, std::string::npos);
  urdf.replace(g0, g1 - g0, "<geometry><mesh filename=\"cube.stl\" scale=\"0.05 0.05 0.05\"/>");
  Write(d / "robot.urdf", urdf);
  json request = json::parse(Read(ShippedRequest("stack_obstacle")));
  // The bundled humanoid's description with that URDF.
  json description = json::parse(Read(std::string(MOTIF_SOURCE_DIR) + "/model/assets/robots/humanoid.json"));
  description["urdf"] = d / "robot.urdf";
  Write(d / "robot.json", description.dump(1));
  request["robot"] = d / "robot.json";
  request["scene"] = std::string(MOTIF_SOURCE_DIR) + "/model/assets/scenes/stack_obstacle.json";
  request["primitive"] = std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack.primitive.json";
  Write(d / "request.json", request.dump(1));
  const RunResult r = Motif("view " + result_ + " --request " + d / "request.json" + " -o " + d / "page.html");
  ASSERT_EQ(r.status, 0) << r.output;
  const json data = PageData(Read(d / "page.html"));
  ASSERT_EQ(data["meshes"].size(), 1u);
  EXPECT_EQ(data["meshes"][0]["positions"].size(), 12u * 9u);
  int mesh_shapes = 0;
  for (const json& b : data["bodies"])
    for (const json& s : b["visual"])
      if (s["type"] == "mesh") {
        ++mesh_shapes;
        EXPECT_EQ(s["mesh"], 0);
        EXPECT_DOUBLE_EQ(s["size"][0].get<double>(), 0.05);
      }
  EXPECT_EQ(mesh_shapes, 1);
}

// ---- execution records (motif execute --record, format in service/execute.h) ----

TEST_F(ViewCli, RecordShowsMeasuredPosesPathAndPhases) {
  TempDir d("record");
  const json result = json::parse(Read(result_));
  const json record = RecordFromResult(result);
  Write(d / "run.record.json", record.dump());
  const RunResult r = Motif("view " + d / "run.record.json" + " -o " + d / "page.html");
  ASSERT_EQ(r.status, 0) << r.output;
  const json data = PageData(Read(d / "page.html"));
  ASSERT_TRUE(data.is_object());
  EXPECT_EQ(data["kind"], "record");
  EXPECT_EQ(BodyNamed(data, "cup_red")["carried"], true);
  EXPECT_EQ(BodyNamed(data, "cup_red")["slot"], "L1");
  ASSERT_EQ(data["nodes"].size(), 2u);
  EXPECT_EQ(data["nodes"][1]["name"], "hold");
  EXPECT_NE(data["summary"]["lines"].dump().find("placement 4.0 mm, tilt 1.5°"), std::string::npos) << data["summary"];
  // The cup is drawn where the record puts it.
  const json& frames = data["frames"]["t"];
  const json& track = data["frames"]["poses"][BodyNamed(data, "cup_red")["track"].get<int>()];
  for (std::size_t f = 0; f < frames.size(); f += 7) {
    std::size_t i = 0;
    while (record["frames"][i]["t"].get<double>() < frames[f].get<double>() - 1e-6) ++i;
    const json& p = record["frames"][i]["objects"][1];
    EXPECT_NEAR(PoseAt(track, static_cast<int>(f)).translation().x(), p[0].get<double>(), 2e-4);
    EXPECT_NEAR(PoseAt(track, static_cast<int>(f)).translation().z(), p[2].get<double>(), 2e-4);
  }
  // L1 in L2's task frame from the measured poses is the rollout's task trajectory.
  const json& x = data["task"]["x"];
  ASSERT_EQ(x.size(), result["task_trajectory"]["x"].size());
  double worst = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(x[i][c].get<double>() - result["task_trajectory"]["x"][i][c].get<double>()));
  EXPECT_NEAR(data["task"]["rotation"][3].get<double>(), data_["task"]["rotation"][3].get<double>(), 1e-4);
  EXPECT_LT(worst, 3e-4);
  EXPECT_FALSE(data["task"].contains("initial_x"));
  EXPECT_EQ(data["clearance"]["values"].size(), x.size());

  // A folder with a record and a result shows the record.
  fs::copy_file(result_, d / "result.json");
  const RunResult folder = Motif("view " + d.path().string() + " -q -o " + d / "folder.html");
  ASSERT_EQ(folder.status, 0) << folder.output;
  EXPECT_EQ(PageData(Read(d / "folder.html"))["kind"], "record");

  // Bad records.
  auto expect = [&](const json& bad, const std::string& needle) {
    Write(d / "bad.json", bad.dump());
    const RunResult b = Motif("view " + d / "bad.json" + " -o " + d / "bad.html");
    EXPECT_EQ(b.status, 2) << b.output;
    EXPECT_NE(b.output.find(needle), std::string::npos) << b.output;
  };
  json bad = record;
  bad["version"] = 2;
  expect(bad, "\"version\": expected 1, got 2");
  bad = record;
  bad["objects"][3] = "cup_purple";
  expect(bad, "\"objects\"[3]: 'cup_purple' is not an object of the scene");
  bad = record;
  bad["frames"][4]["objects"][1][3] = 2.0;
  expect(bad, "\"frames\"[4]: \"objects\"[1] (cup_red): expected a unit quaternion");
  bad = record;
  bad["frames"][9]["q"].erase(0);
  expect(bad, "\"frames\"[9]: \"q\": expected 23 numbers, got 22");
}

// The record motif execute --record writes for the same movement executed in Bullet.
TEST_F(ViewCli, RealExecutionRecord) {
  const std::string path = StackObstacleRecord();
  if (!fs::exists(path)) GTEST_SKIP() << "motif execute wrote no record (motif execute ... --record failed)";
  const json record = json::parse(Read(path));
  ASSERT_EQ(record["format"], "motif-execution-record");
  TempDir d("real_record");
  const RunResult r = Motif("view " + path + " -o " + d / "page.html");
  ASSERT_EQ(r.status, 0) << r.output;
  const json data = PageData(Read(d / "page.html"));
  EXPECT_EQ(data["kind"], "record");
  EXPECT_EQ(BodyNamed(data, "cup_red")["carried"], true);
  // Decimated from the 100 Hz control steps to 60 per second.
  const double duration = record["frames"].back()["t"].get<double>() - record["frames"].front()["t"].get<double>();
  EXPECT_EQ(data["decimation"]["input_frames"], record["frames"].size());
  EXPECT_LE(data["frames"]["t"].size(), static_cast<std::size_t>(std::floor(duration * 60) + 1));
  // Every phase is a node, in order.
  ASSERT_EQ(data["nodes"].size(), record["phases"].size());
  for (std::size_t i = 0; i < record["phases"].size(); ++i) EXPECT_EQ(data["nodes"][i]["name"], record["phases"][i]["name"]);
  // The measured path ends where the outcome says L1 was placed: within its placement error
  // (plus rounding) of the primitive's final mean.
  const json& x = data["task"]["x"];
  const json& mean = data["task"]["mean"];
  double gap = 0;
  for (int c = 0; c < 3; ++c) gap += std::pow(x.back()[c].get<double>() - mean.back()[c].get<double>(), 2);
  EXPECT_NEAR(std::sqrt(gap), record["outcome"]["placement_error_m"].get<double>(), 1e-3);
  EXPECT_TRUE(data["clearance"].is_object());
}

// ---- bad input: exit status 2 and a message naming the thing ----

TEST_F(ViewCli, BadInputExitsTwoNamingTheProblem) {
  TempDir d("bad");
  auto expect = [&](const std::string& args, const std::string& needle) {
    const RunResult r = Motif("view " + args + " -o " + d / "out.html");
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(needle), std::string::npos) << args << "\n" << r.output;
  };
  expect(d / "missing.json", "no such file or folder");
  Write(d / "broken.json", "{\"name\": ");
  expect(d / "broken.json", "broken.json: name: malformed JSON");  // ParseJson names where it broke
  expect(ShippedRequest("stack_obstacle"), "expected a motif solve result");

  json result = json::parse(Read(result_));
  json wrong = result;
  wrong["trajectory"]["joints"].erase(0);
  Write(d / "joints.json", wrong.dump());
  expect(d / "joints.json", "\"trajectory\": \"q\"[0]: expected 22 numbers");

  wrong = result;
  wrong["trajectory"]["joints"][0] = "no_such_joint";
  Write(d / "names.json", wrong.dump());
  expect(d / "names.json", "\"trajectory\": \"joints\": expected the 23 joints of request");

  wrong = result;
  wrong["trajectory"]["q"][3][2] = "NaN";
  Write(d / "nan.json", wrong.dump());
  expect(d / "nan.json", "\"trajectory\": \"q\"[3][2]: expected a finite number, got \"NaN\"");

  wrong = result;
  wrong["task_trajectory"]["x"].erase(5);
  Write(d / "task.json", wrong.dump());
  expect(d / "task.json", "\"task_trajectory\": \"x\": expected");

  wrong = result;
  wrong["name"] = "somebody_elses";
  Write(d / "name.json", wrong.dump());
  expect(d / "name.json", "not a shipped request (service/requests/); give --request");

  Write(d / "invalid.json", json{{"name", "x"}, {"status", "invalid input"}, {"message", "bad scene"}}.dump());
  expect(d / "invalid.json", "the result has no trajectory (status \"invalid input\": bad scene)");

  TempDir empty("empty");
  expect(empty.path().string(), "found 0 records and 0 results");
  TempDir two("two");
  fs::copy_file(result_, two / "a.json");
  fs::copy_file(result_, two / "b.json");
  expect(two.path().string(), "found 0 records and 2 results");

  expect(result_ + " --max-frames 1", "--max-frames: expected at least 2");
  expect(result_ + " --request " + d / "missing_request.json", "missing_request.json");
}

}  // namespace
}  // namespace motif::viewer::testing
