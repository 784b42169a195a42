// Scene files: the four bundled experiments load and attach to the humanoid; every kind of
// malformed input is an InputError naming the file, the entry and what was expected; object
// bodies get the documented inertia, grasp frames and parents (a tray carries its cups).
#include "model/error.h"
#include "model/kinematics.h"
#include "model/scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

namespace motif {
namespace {

namespace fs = std::filesystem;

const char* const kScenes[] = {"stack_left", "stack_obstacle", "rotate_box", "bimanual_stack"};

std::string ScenePath(const std::string& name) { return SceneDirectory() + "/" + name + ".json"; }

Model Humanoid() { return LoadUrdf(DefaultRobotPath()); }

// The message of the InputError that `fn` throws ("" and a test failure if none).
template <typename Fn>
std::string ErrorOf(Fn&& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected InputError, nothing was thrown";
  return "";
}

// ---- the bundled scenes ----

TEST(BundledScenes, DefaultSceneIsStackLeft) {
  EXPECT_EQ(DefaultScenePath(), ScenePath("stack_left"));
  EXPECT_EQ(SceneDirectory(), std::string(MOTIF_ASSET_DIR) + "/scenes");
  EXPECT_TRUE(fs::exists(DefaultScenePath()));
}

TEST(BundledScenes, AllLoadAndAttachToTheHumanoid) {
  for (const char* name : kScenes) {
    SCOPED_TRACE(name);
    const Scene scene = LoadScene(ScenePath(name));
    EXPECT_EQ(scene.name, name);
    EXPECT_EQ(scene.source, ScenePath(name));
    EXPECT_FALSE(scene.description.empty());
    ASSERT_GE(scene.objects.size(), 3u);

    Model model = Humanoid();
    const int robot_bodies = model.num_bodies();
    const int nq = model.nq();
    const double robot_mass = model.RobotMass();
    AddScene(model, scene);
    EXPECT_EQ(model.num_bodies(), robot_bodies + static_cast<int>(scene.objects.size()));
    EXPECT_EQ(model.nq(), nq) << "objects must not add coordinates";
    EXPECT_DOUBLE_EQ(model.RobotMass(), robot_mass) << "objects are not robot mass";

    for (const SceneObject& o : scene.objects) {
      SCOPED_TRACE(o.name);
      const int b = model.FindBody(o.name);
      ASSERT_GT(b, 0);
      const Body& body = model.body(b);
      EXPECT_TRUE(body.is_object);
      EXPECT_FALSE(body.joint.moving());
      EXPECT_EQ(body.saliency, o.saliency);
      EXPECT_EQ(body.collisions.size(), o.shapes.size());
      EXPECT_EQ(body.X_BGrasp.has_value(), o.X_OGrasp.has_value());
      EXPECT_EQ(model.body(body.parent).name, o.parent);
      EXPECT_GT(body.inertial.mass, 0.0);
    }

    // Exactly one table, with its top at about 0.75 m; L1 and L2 by saliency.
    int tables = 0;
    std::vector<std::pair<double, std::string>> by_saliency;
    for (const SceneObject& o : scene.objects) {
      if (o.role == SceneRole::kTable) {
        ++tables;
        const Geometry& top = o.shapes.front();
        ASSERT_EQ(top.kind, Geometry::Kind::kBox);
        const double top_z = (o.X_PO * top.X_BG).translation().z() + 0.5 * top.size.z();
        EXPECT_NEAR(top_z, 0.75, 0.03);
      }
      if (o.role == SceneRole::kObject) by_saliency.emplace_back(o.saliency, o.name);
    }
    EXPECT_EQ(tables, 1);
    std::sort(by_saliency.rbegin(), by_saliency.rend());
    ASSERT_GE(by_saliency.size(), 2u);
    EXPECT_DOUBLE_EQ(by_saliency[0].first, 0.9);
    EXPECT_DOUBLE_EQ(by_saliency[1].first, 0.7);

    Data data(model);
    ForwardKinematics(model, data, SceneStartConfiguration(model, scene));
    // Objects rest on the table: their frames are at the table-top height (tray cups on the tray).
    for (const SceneObject& o : scene.objects) {
      if (o.role != SceneRole::kObject) continue;
      EXPECT_GT(data.X_WB[model.BodyIndex(o.name)].translation().z(), 0.74) << o.name;
    }
  }
}

TEST(BundledScenes, ExperimentSpecifics) {
  {
    const Scene s = LoadScene(ScenePath("stack_left"));
    EXPECT_EQ(s.objects[1].name, "cup_red");
    EXPECT_DOUBLE_EQ(s.objects[1].saliency, 0.9);
    EXPECT_EQ(s.objects[2].name, "cup_blue");
    EXPECT_DOUBLE_EQ(s.objects[2].saliency, 0.7);
  }
  {
    // The obstacle stands between the cups and is taller than the stacking height, so
    // the straight line from L1 to its place on L2 passes through it.
    const Scene s = LoadScene(ScenePath("stack_obstacle"));
    const SceneObject* red = nullptr;
    const SceneObject* blue = nullptr;
    const SceneObject* obstacle = nullptr;
    for (const SceneObject& o : s.objects) {
      if (o.name == "cup_red") red = &o;
      if (o.name == "cup_blue") blue = &o;
      if (o.role == SceneRole::kObstacle) obstacle = &o;
    }
    ASSERT_TRUE(red && blue && obstacle);
    const Vec3 start = red->X_PO.translation();
    const Vec3 goal = blue->X_PO.translation() + Vec3(0, 0, 0.12);
    const Iso3 X_WBox = obstacle->X_PO * obstacle->shapes.front().X_BG;
    const Vec3 half = 0.5 * obstacle->shapes.front().size;
    bool hits = false;
    for (int k = 0; k <= 100; ++k) {
      const Vec3 p = start + (goal - start) * (k / 100.0);
      const Vec3 local = X_WBox.inverse() * p;  // the cup's bottom centre on the line
      hits |= (local.array().abs() < half.array()).all();
    }
    EXPECT_TRUE(hits);
  }
  {
    // bimanual_stack: the tray's cups are its children (listed before it in the file).
    const Scene s = LoadScene(ScenePath("bimanual_stack"));
    int on_tray = 0;
    for (const SceneObject& o : s.objects) on_tray += o.parent == "tray";
    EXPECT_EQ(on_tray, 2);
  }
}

// ---- parsing details ----

const char* const kCup =
    R"({"name": "cup", "pose": {"xyz": [0.4, 0.1, 0.75]},
        "shapes": [{"type": "cylinder", "radius": 0.04, "length": 0.12, "pose": {"xyz": [0, 0, 0.06]}}]})";

TEST(ParseScene, DefaultsAndFields) {
  const Scene s = ParseScene(std::string(R"({"objects": [)") + kCup + "]}", "dir/my_scene.json");
  EXPECT_EQ(s.name, "my_scene");  // default: the file's stem
  ASSERT_EQ(s.objects.size(), 1u);
  const SceneObject& o = s.objects[0];
  EXPECT_EQ(o.role, SceneRole::kObject);
  EXPECT_STREQ(SceneRoleName(o.role), "object");
  EXPECT_EQ(o.parent, "world");
  EXPECT_EQ(o.saliency, 0.0);
  EXPECT_EQ(o.mass, 0.2);
  EXPECT_FALSE(o.X_OGrasp.has_value());
  EXPECT_TRUE(o.X_PO.translation().isApprox(Vec3(0.4, 0.1, 0.75)));
  ASSERT_EQ(o.shapes.size(), 1u);
  EXPECT_EQ(o.shapes[0].kind, Geometry::Kind::kCylinder);
  EXPECT_TRUE(o.shapes[0].size.isApprox(Vec3(0.04, 0.12, 0.0)));
  EXPECT_TRUE(s.q0.empty());
}

TEST(ParseScene, QuaternionAndRpyAgree) {
  // rpy as in URDF: R = Rz(y) Ry(p) Rx(r).
  const double r = 0.3, p = -0.4, y = 1.1;
  const Eigen::Quaterniond q = Eigen::AngleAxisd(y, Vec3::UnitZ()) * Eigen::AngleAxisd(p, Vec3::UnitY()) *
                               Eigen::AngleAxisd(r, Vec3::UnitX());
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                R"({"objects": [
                  {"name": "a", "pose": {"rpy": [%.17g, %.17g, %.17g]}, "shapes": [{"type": "sphere", "radius": 0.1}]},
                  {"name": "b", "pose": {"quat": [%.17g, %.17g, %.17g, %.17g]}, "shapes": [{"type": "sphere", "radius": 0.1}]}]})",
                r, p, y, q.w(), q.x(), q.y(), q.z());
  const Scene s = ParseScene(buf, "angles.json");
  EXPECT_TRUE(s.objects[0].X_PO.linear().isApprox(s.objects[1].X_PO.linear(), 1e-12));
  EXPECT_TRUE(s.objects[0].X_PO.linear().isApprox(q.toRotationMatrix(), 1e-12));
}

TEST(ParseScene, NearlyUnitQuaternionIsAcceptedAndNormalised) {
  const Scene s = ParseScene(
      R"({"objects": [{"name": "a", "pose": {"quat": [1.0000005, 0, 0, 0]}, "shapes": [{"type": "sphere", "radius": 0.1}]}]})",
      "q.json");
  EXPECT_TRUE(s.objects[0].X_PO.linear().isApprox(Mat3::Identity(), 1e-15));
}

TEST(ParseScene, AllShapeKinds) {
  const Scene s = ParseScene(R"({"objects": [{"name": "thing", "pose": {},
      "shapes": [{"type": "box", "size": [0.1, 0.2, 0.3]}, {"type": "sphere", "radius": 0.05},
                 {"type": "cylinder", "radius": 0.02, "length": 0.1}, {"type": "capsule", "radius": 0.03, "length": 0.2}]}]})",
                             "kinds.json");
  const auto& g = s.objects[0].shapes;
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(g[0].kind, Geometry::Kind::kBox);
  EXPECT_TRUE(g[0].size.isApprox(Vec3(0.1, 0.2, 0.3)));
  EXPECT_EQ(g[1].kind, Geometry::Kind::kSphere);
  EXPECT_DOUBLE_EQ(g[1].size.x(), 0.05);
  EXPECT_EQ(g[2].kind, Geometry::Kind::kCylinder);
  EXPECT_EQ(g[3].kind, Geometry::Kind::kCapsule);
  EXPECT_TRUE(g[3].size.isApprox(Vec3(0.03, 0.2, 0.0)));
}

// ---- malformed input ----

struct BadCase {
  const char* label;
  std::string json;
  std::vector<std::string> expected;  // substrings of the message (besides the file name)
};

// A scene whose objects[1] is `cup` with `patch` spliced into its fields.
std::string WithCup(const std::string& patch) {
  return std::string(R"({"name": "t", "objects": [
      {"name": "table", "role": "table", "pose": {"xyz": [0.6, 0, 0]}, "shapes": [{"type": "box", "size": [0.6, 1, 0.04]}]},
      {"name": "cup", )") +
         patch + "}]}";
}
const char* const kCupShape = R"("shapes": [{"type": "cylinder", "radius": 0.04, "length": 0.12}])";
const char* const kCupPose = R"("pose": {"xyz": [0.4, 0.1, 0.75]})";
std::string Cup(const std::string& extra) {
  return WithCup(std::string(kCupPose) + ", " + kCupShape + (extra.empty() ? "" : ", " + extra));
}

std::vector<BadCase> BadCases() {
  const std::string entry = "objects[1] (\"cup\")";
  return {
      {"unknown object field", Cup(R"("colour": "red")"), {entry, "unknown field \"colour\""}},
      {"unknown top-level field", R"({"objects": [], "gravity": 9.81})", {"unknown field \"gravity\""}},
      {"unknown pose field", WithCup(std::string(R"("pose": {"xyz": [0,0,0], "euler": [0,0,0]}, )") + kCupShape),
       {entry, "\"pose\"", "unknown field \"euler\""}},
      {"unknown shape field", WithCup(std::string(kCupPose) + R"(, "shapes": [{"type": "sphere", "radius": 0.1, "size": [1,1,1]}])"),
       {entry, "\"shapes\"[0]", "unknown field \"size\""}},
      {"missing name",
       std::string(R"({"objects": [{"name": "a", "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]},
                                   {"pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]}]})"),
       {"objects[1]", "\"name\""}},
      {"empty name", R"({"objects": [{"name": "", "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]}]})",
       {"objects[0]", "\"name\""}},
      {"name is not a string",
       R"({"objects": [{"name": 7, "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]}]})", {"objects[0]", "\"name\""}},
      {"duplicate name",
       std::string(R"({"objects": [{"name": "cup", "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]},
                                   {"name": "box", "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]},
                                   {"name": "cup", "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]}]})"),
       {"objects[2] (\"cup\")", "duplicate", "objects[0]"}},
      {"reserved name world",
       R"({"objects": [{"name": "world", "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]}]})",
       {"objects[0] (\"world\")", "reserved"}},
      {"unknown parent", Cup(R"("parent": "shelf")"), {entry, "\"parent\"", "\"shelf\"", "expected \"world\""}},
      {"parent cycle",
       std::string(R"({"objects": [{"name": "w", "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]},
                                   {"name": "a", "parent": "b", "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]},
                                   {"name": "b", "parent": "a", "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]}]})"),
       {"objects[1] (\"a\")", "cycle", "a -> b -> a"}},
      {"own parent", Cup(R"("parent": "cup")"), {entry, "cycle"}},
      {"bad shape type", WithCup(std::string(kCupPose) + R"(, "shapes": [{"type": "cone", "radius": 0.1}])"),
       {entry, "\"shapes\"[0]", "unknown shape type \"cone\""}},
      {"shape without type", WithCup(std::string(kCupPose) + R"(, "shapes": [{"radius": 0.1}])"),
       {entry, "\"shapes\"[0]", "\"type\""}},
      {"zero radius", WithCup(std::string(kCupPose) + R"(, "shapes": [{"type": "cylinder", "radius": 0, "length": 0.1}])"),
       {entry, "\"shapes\"[0]", "expected \"radius\" > 0"}},
      {"negative length", WithCup(std::string(kCupPose) + R"(, "shapes": [{"type": "capsule", "radius": 0.1, "length": -0.2}])"),
       {entry, "\"shapes\"[0]", "expected \"length\" > 0"}},
      {"missing radius", WithCup(std::string(kCupPose) + R"(, "shapes": [{"type": "sphere"}])"),
       {entry, "\"shapes\"[0]", "\"radius\""}},
      {"negative box size", WithCup(std::string(kCupPose) + R"(, "shapes": [{"type": "sphere", "radius": 1}, {"type": "box", "size": [0.1, -0.1, 0.1]}])"),
       {entry, "\"shapes\"[1]", "\"size\"", "> 0"}},
      {"box size of two", WithCup(std::string(kCupPose) + R"(, "shapes": [{"type": "box", "size": [0.1, 0.1]}])"),
       {entry, "\"shapes\"[0]", "array of 3 numbers"}},
      {"no shapes", WithCup(kCupPose), {entry, "\"shapes\""}},
      {"empty shapes", WithCup(std::string(kCupPose) + R"(, "shapes": [])"), {entry, "\"shapes\"", "at least one"}},
      {"missing pose", WithCup(kCupShape), {entry, "\"pose\""}},
      {"overflowing number", WithCup(std::string(R"("pose": {"xyz": [0.4, 0.1, 1e999]}, )") + kCupShape),
       {entry, "\"pose\"", "\"xyz\"[2]", "line 3", "overflow"}},
      {"number given as string", WithCup(std::string(R"("pose": {"xyz": [0.4, "0.1", 0.75]}, )") + kCupShape),
       {entry, "\"xyz\"[1]", "expected a number"}},
      {"NaN literal", WithCup(std::string(R"("pose": {"xyz": [0.4, NaN, 0.75]}, )") + kCupShape),
       {entry, "\"xyz\"[1]", "malformed JSON", "line 3"}},
      {"non-unit quaternion", WithCup(std::string(R"("pose": {"quat": [0.9, 0, 0, 0]}, )") + kCupShape),
       {entry, "\"quat\"", "unit quaternion", "0.9"}},
      {"quaternion slightly off", WithCup(std::string(R"("pose": {"quat": [1.00001, 0, 0, 0]}, )") + kCupShape),
       {entry, "\"quat\"", "unit quaternion"}},
      {"quaternion and rpy", WithCup(std::string(R"("pose": {"quat": [1, 0, 0, 0], "rpy": [0, 0, 0]}, )") + kCupShape),
       {entry, "\"pose\"", "not both"}},
      {"bad grasp pose", Cup(R"("grasp": {"xyz": [0, 0]})"), {entry, "\"grasp\"", "array of 3 numbers"}},
      {"saliency above 1", Cup(R"("saliency": 1.5)"), {entry, "\"saliency\"", "[0, 1]"}},
      {"saliency below 0", Cup(R"("saliency": -0.1)"), {entry, "\"saliency\"", "[0, 1]"}},
      {"zero mass", Cup(R"("mass": 0)"), {entry, "\"mass\" > 0"}},
      {"bad role", Cup(R"("role": "furniture")"), {entry, "\"role\"", "\"furniture\""}},
      {"duplicate key", Cup(R"("saliency": 0.5, "saliency": 0.6)"), {entry, "\"saliency\"", "duplicate key"}},
      {"malformed JSON", WithCup(std::string(kCupPose) + " " + kCupShape),
       {"objects[1] (\"cup\")", "malformed JSON", "line 3", "column"}},
      {"truncated JSON", R"({"objects": [{"name": "cup", "pose": )", {"objects[0] (\"cup\")", "malformed JSON"}},
      {"not an object", R"([1, 2, 3])", {"expected a JSON object"}},
      {"objects not an array", R"({"objects": {"name": "cup"}})", {"objects", "expected an array"}},
      {"missing objects", R"({"name": "empty"})", {"\"objects\""}},
      {"q0 not a number", std::string(R"({"robot": {"q0": {"head_tilt": "down"}}, "objects": []})"),
       {"robot.q0", "\"head_tilt\"", "expected a number"}},
      {"unknown robot field", std::string(R"({"robot": {"urdf": "x.urdf"}, "objects": []})"),
       {"robot", "unknown field \"urdf\""}},
  };
}

// ctest lists the parameter: print its label, not its bytes.
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.label; }

class MalformedScene : public ::testing::TestWithParam<BadCase> {};

TEST_P(MalformedScene, ThrowsInputErrorNamingFileAndEntry) {
  const BadCase& c = GetParam();
  const std::string message = ErrorOf([&] { ParseScene(c.json, "bad_scene.json"); });
  EXPECT_EQ(message.rfind("bad_scene.json: ", 0), 0u) << message;
  for (const std::string& part : c.expected) EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
}

INSTANTIATE_TEST_SUITE_P(Scene, MalformedScene, ::testing::ValuesIn(BadCases()),
                         [](const ::testing::TestParamInfo<BadCase>& param_info) {
                           std::string name;
                           for (const char* p = param_info.param.label; *p; ++p)
                             name += std::isalnum(static_cast<unsigned char>(*p)) ? *p : '_';
                           return name;
                         });

TEST(LoadScene, FixtureFilesNameTheFile) {
  const std::string dir = std::string(MOTIF_TEST_DATA_DIR) + "/scenes";
  {
    const std::string path = dir + "/bad_quaternion.json";
    const std::string message = ErrorOf([&] { LoadScene(path); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("objects[2] (\"cup_blue\"): \"pose\": \"quat\""), std::string::npos) << message;
  }
  {
    const std::string path = dir + "/missing_comma.json";
    const std::string message = ErrorOf([&] { LoadScene(path); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("objects[1] (\"cup_red\")"), std::string::npos) << message;
    EXPECT_NE(message.find("line 8"), std::string::npos) << message;
  }
  {
    const std::string path = dir + "/does_not_exist.json";
    const std::string message = ErrorOf([&] { LoadScene(path); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
  }
}

// ---- attaching to a model ----

TEST(AddScene, ObjectsInAnyOrderAndInertiaOfTheFirstShape) {
  const Scene s = ParseScene(R"({"objects": [
      {"name": "cup", "parent": "tray", "mass": 0.3, "pose": {"xyz": [0.05, 0, 0.02]},
       "shapes": [{"type": "cylinder", "radius": 0.04, "length": 0.12, "pose": {"xyz": [0, 0, 0.06], "rpy": [1.5707963267948966, 0, 0]}},
                  {"type": "sphere", "radius": 0.5}],
       "grasp": {"xyz": [0, 0, 0.06], "rpy": [0, 1.5707963267948966, 0]}, "saliency": 0.4},
      {"name": "tray", "parent": "table", "mass": 0.5, "pose": {"xyz": [0, 0, 0.75]},
       "shapes": [{"type": "box", "size": [0.3, 0.2, 0.02]}]},
      {"name": "table", "role": "table", "pose": {"xyz": [0.6, 0, 0]}, "shapes": [{"type": "capsule", "radius": 0.1, "length": 0.4}], "mass": 2}]})",
                             "order.json");
  Model model;
  AddScene(model, s);
  ASSERT_EQ(model.num_bodies(), 4);
  const Body& cup = model.body(model.BodyIndex("cup"));
  EXPECT_EQ(model.body(cup.parent).name, "tray");
  EXPECT_EQ(model.body(model.body(model.BodyIndex("tray")).parent).name, "table");
  EXPECT_TRUE(cup.is_object);
  EXPECT_DOUBLE_EQ(cup.saliency, 0.4);
  ASSERT_TRUE(cup.X_BGrasp.has_value());
  EXPECT_TRUE(cup.X_BGrasp->translation().isApprox(Vec3(0, 0, 0.06)));
  EXPECT_EQ(cup.collisions.size(), 2u);
  // Cylinder turned about x: its axis is the body's -y, so Iyy is the axial moment.
  const double m = 0.3, r = 0.04, h = 0.12;
  EXPECT_DOUBLE_EQ(cup.inertial.mass, m);
  EXPECT_TRUE(cup.inertial.com.isApprox(Vec3(0, 0, 0.06)));
  const double radial = m * (3 * r * r + h * h) / 12, axial = m * r * r / 2;
  EXPECT_NEAR(cup.inertial.inertia(0, 0), radial, 1e-12);
  EXPECT_NEAR(cup.inertial.inertia(1, 1), axial, 1e-12);
  EXPECT_NEAR(cup.inertial.inertia(2, 2), radial, 1e-12);
  EXPECT_NEAR(cup.inertial.inertia(0, 1), 0.0, 1e-12);
  const Body& tray = model.body(model.BodyIndex("tray"));
  EXPECT_NEAR(tray.inertial.inertia(2, 2), 0.5 * (0.09 + 0.04) / 12, 1e-12);
  // Capsule: cylinder plus two hemispheres, mass shared by volume.
  const Body& table = model.body(model.BodyIndex("table"));
  const double vc = 0.4, vs = 4.0 / 3.0 * 0.1, mc = 2 * vc / (vc + vs), ms = 2 - mc;
  EXPECT_NEAR(table.inertial.inertia(2, 2), mc * 0.01 / 2 + ms * 0.4 * 0.01, 1e-12);
  EXPECT_NEAR(table.inertial.inertia(0, 0), mc * (0.16 / 12 + 0.01 / 4) + ms * (0.4 * 0.01 + 0.16 / 4 + 3.0 * 0.4 * 0.1 / 8),
              1e-12);
}

TEST(AddScene, TrayCarriesItsCups) {
  Model model = Humanoid();
  AddScene(model, LoadScene(ScenePath("bimanual_stack")));
  Data data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
  ForwardKinematics(model, data, q);
  const int tray = model.BodyIndex("tray");
  const int green = model.BodyIndex("cup_green"), yellow = model.BodyIndex("cup_yellow");
  const Iso3 X_TG = data.X_WB[tray].inverse() * data.X_WB[green];
  const Iso3 X_TY = data.X_WB[tray].inverse() * data.X_WB[yellow];
  const Vec3 green_before = data.X_WB[green].translation();
  const Vec3 red_before = data.X_WB[model.BodyIndex("cup_red")].translation();

  Iso3 moved = model.body(tray).joint.X_PJ;
  moved.translation() += Vec3(0.1, -0.2, 0.05);
  moved.linear() = Eigen::AngleAxisd(0.7, Vec3::UnitZ()).toRotationMatrix() * moved.linear();
  model.mutable_body(tray).joint.X_PJ = moved;
  ForwardKinematics(model, data, q);

  EXPECT_TRUE(data.X_WB[tray].isApprox(moved, 1e-12));
  EXPECT_TRUE(data.X_WB[green].isApprox(moved * X_TG, 1e-12));
  EXPECT_TRUE(data.X_WB[yellow].isApprox(moved * X_TY, 1e-12));
  EXPECT_GT((data.X_WB[green].translation() - green_before).norm(), 0.1) << "the cup moved with the tray";
  EXPECT_TRUE(data.X_WB[model.BodyIndex("cup_red")].translation().isApprox(red_before)) << "other objects stay";
}

TEST(AddScene, NameClashWithARobotBody) {
  Model model = Humanoid();
  const Scene s = ParseScene(R"({"objects": [{"name": "mug", "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]},
                                             {"name": "torso", "pose": {}, "shapes": [{"type": "sphere", "radius": 0.1}]}]})",
                             "clash.json");
  const std::string message = ErrorOf([&] { AddScene(model, s); });
  EXPECT_NE(message.find("clash.json: objects[1] (\"torso\")"), std::string::npos) << message;
}

TEST(AddScene, UnknownParentInAHandBuiltScene) {
  Model model;
  Scene s;
  s.source = "built";
  SceneObject o;
  o.name = "cup";
  o.parent = "ghost";
  Geometry g;
  g.size = Vec3(0.1, 0, 0);
  o.shapes.push_back(g);
  s.objects.push_back(o);
  const std::string message = ErrorOf([&] { AddScene(model, s); });
  EXPECT_NE(message.find("built: objects[0] (\"cup\")"), std::string::npos) << message;
  EXPECT_NE(message.find("\"ghost\""), std::string::npos) << message;
}

// ---- start configuration ----

TEST(SceneStartConfiguration, SetsNamedJointsAndClamps) {
  const Model model = Humanoid();
  Scene s = ParseScene(R"({"robot": {"q0": {"head_tilt": 0.5, "left_elbow": -0.3, "torso_pitch": 5.0}}, "objects": []})",
                       "start.json");
  const Eigen::VectorXd q = SceneStartConfiguration(model, s);
  ASSERT_EQ(q.size(), model.nq());
  EXPECT_DOUBLE_EQ(q[model.CoordinateIndex("head_tilt")], 0.5);
  EXPECT_DOUBLE_EQ(q[model.CoordinateIndex("left_elbow")], -0.3);
  const int pitch = model.CoordinateIndex("torso_pitch");
  EXPECT_DOUBLE_EQ(q[pitch], model.coordinate(pitch).upper) << "clamped into the limits";
  for (int i = 0; i < model.nq(); ++i) {
    const std::string& n = model.coordinate(i).name;
    if (n != "head_tilt" && n != "left_elbow" && n != "torso_pitch") {
      EXPECT_EQ(q[i], 0.0) << n;
    }
  }
}

TEST(SceneStartConfiguration, UnknownJointThrows) {
  const Model model = Humanoid();
  const Scene s = ParseScene(R"({"robot": {"q0": {"left_knee": 0.2}}, "objects": []})", "knee.json");
  const std::string message = ErrorOf([&] { SceneStartConfiguration(model, s); });
  EXPECT_NE(message.find("knee.json"), std::string::npos) << message;
  EXPECT_NE(message.find("\"left_knee\""), std::string::npos) << message;
  // A mimic joint has no coordinate of its own either.
  const Scene m = ParseScene(R"({"robot": {"q0": {"left_gripper_mimic": 0.01}}, "objects": []})", "mimic.json");
  EXPECT_NE(ErrorOf([&] { SceneStartConfiguration(model, m); }).find("left_gripper_mimic"), std::string::npos);
}

}  // namespace
}  // namespace motif
