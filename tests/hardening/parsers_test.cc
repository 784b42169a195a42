// Issue 9, one regression test per class of bad input the careful-user trial found, run
// through the real command line: each must exit 2 with a message naming the field (and never
// crash, hang or answer "internal error"), or give the correct result.
#include "tests/hardening/hardening_support.h"

#include <nlohmann/json.hpp>

#include <functional>
#include <vector>

namespace motif::hardening {
namespace {

class Parsers : public HardeningTest {
 protected:
  std::string Scene() const { return Source("model/assets/scenes/stack_left.json"); }
  std::string Primitive() const { return Source("service/requests/stack.primitive.json"); }
  // A request with `extra` fields spliced in ("" for none).
  std::string Request(const std::string& extra, const std::string& primitive = "") const {
    return Write("request.json", "{\"scene\": \"" + Scene() + "\", \"primitive\": \"" +
                                     (primitive.empty() ? Primitive() : primitive) + "\"" +
                                     (extra.empty() ? "" : ", " + extra) + "}");
  }
  std::string Urdf(const std::string& link_body, const std::string& joint_body = "") const {
    return Write("robot.urdf", "<robot name=\"r\">\n  <link name=\"base\"/>\n  <link name=\"arm\">\n" + link_body +
                                   "\n  </link>\n  <joint name=\"shoulder\" type=\"revolute\"><parent link=\"base\"/>"
                                   "<child link=\"arm\"/><axis xyz=\"0 0 1\"/>\n" +
                                   (joint_body.empty() ? "<limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/>"
                                                       : joint_body) +
                                   "</joint>\n</robot>\n");
  }
  std::string EditedPrimitive(const std::function<void(nlohmann::json&)>& edit) const {
    nlohmann::json j = nlohmann::json::parse(Read(Primitive()));
    edit(j);
    return Write("edited.primitive.json", j.dump());
  }
};

// ---- crashes ----

TEST_F(Parsers, DeeplyNestedJsonIsRefusedAtTheLimit) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  MOTIF_EXPECT_INPUT_ERROR(Motif("solve " + Request("\"solver\": {\"options\": {\"x\": " + deep + "}}")),
                           "request.json: solver: \"options\": \"x\"", "nesting deeper than the limit of 64");
  const std::string scene = Write("inline.json", "{\"scene\": {\"objects\": " + deep + "}, \"primitive\": \"" +
                                                     Primitive() + "\"}");
  MOTIF_EXPECT_INPUT_ERROR(Motif("solve " + scene), "inline.json: scene: \"objects\"[0]", "nesting deeper");
  MOTIF_EXPECT_INPUT_ERROR(Motif("inspect --scene " + Write("deep.json", "{\"objects\": " + deep + "}")), "objects",
                           "nesting deeper");
}

TEST_F(Parsers, AbsurdShapeSizeInASceneIsAnInputError) {
  // 1e300 is refused by the JSON number limit, 1e5 by the shape size limit.
  const std::string huge = Write("huge.json", R"({"objects": [{"name": "slab", "pose": {"xyz": [2, 0, 0]},
      "shapes": [{"type": "box", "size": [1e300, 1, 1]}]}]})");
  MOTIF_EXPECT_INPUT_ERROR(Motif("inspect --scene " + huge), "objects[0] (\"slab\")", "\"size\"[0]", "1e+15");
  const std::string big = Write("big.json", R"({"objects": [{"name": "slab", "pose": {"xyz": [2, 0, 0]},
      "shapes": [{"type": "sphere", "radius": 1e5}]}]})");
  MOTIF_EXPECT_INPUT_ERROR(Motif("inspect --scene " + big), "objects[0] (\"slab\")", "\"radius\"", "kMaxShapeSize");
}

TEST_F(Parsers, AbsurdShapeSizeInAUrdfIsAnInputError) {
  MOTIF_EXPECT_INPUT_ERROR(
      Motif("inspect " + Urdf("<collision><geometry><cylinder radius=\"1e308\" length=\"0.1\"/></geometry></collision>")),
      "link 'arm'", "<cylinder radius>", "|x| <= 1000");
}

TEST_F(Parsers, PrimitiveWithAbsurdMagnitudeIsAnInputError) {
  const std::string p = EditedPrimitive([](nlohmann::json& j) { j["mean"][0][0] = 1e300; });
  MOTIF_EXPECT_INPUT_ERROR(Motif("solve " + Request("", p)), "mean[0][0]", "|x| <= 1e+15");
  const std::string q = EditedPrimitive([](nlohmann::json& j) { j["mean"][0][0] = 1e5; });
  MOTIF_EXPECT_INPUT_ERROR(Motif("solve " + Request("", q)), "'mean[0][0]'", "|x| <= 1000");
}

// ---- hangs and unbounded memory ----

TEST_F(Parsers, LongUrdfChainIsRefusedQuicklyAndAThousandJointsLoadInTime) {
  auto chain = [](int n) {
    std::string s = "<robot name=\"chain\">\n<link name=\"l0\"/>\n";
    for (int i = 1; i <= n; ++i)
      s += "<link name=\"l" + std::to_string(i) + "\"/><joint name=\"j" + std::to_string(i) +
           "\" type=\"revolute\"><parent link=\"l" + std::to_string(i - 1) + "\"/><child link=\"l" +
           std::to_string(i) + "\"/><origin xyz=\"0 0 0.01\"/><axis xyz=\"0 1 0\"/>"
           "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n";
    return s + "</robot>\n";
  };
  const RunResult big = Motif("inspect " + Write("c20000.urdf", chain(20000)) + " --closest 0", 60);
  MOTIF_EXPECT_INPUT_ERROR(big, "c20000.urdf", "more than 1000 joints", "kMaxJoints");
  EXPECT_LT(big.seconds, 10.0);
  const RunResult ok = Motif("inspect " + Write("c1000.urdf", chain(1000)) + " --closest 0", 120);
  EXPECT_EQ(ok.status, 0) << ok.output.substr(0, 2000);
  EXPECT_NE(ok.output.find("DOF       1000 coordinates"), std::string::npos) << ok.output.substr(0, 500);
  EXPECT_LT(ok.seconds, 60.0);
}

// ---- silent or unhelpful ----

TEST_F(Parsers, OverflowingJsonNumbersAreInputErrors) {
  MOTIF_EXPECT_INPUT_ERROR(Motif("solve " + Request("\"duration\": 1e999")), "request.json: duration:", "overflow");
  MOTIF_EXPECT_INPUT_ERROR(Motif("solve " + Request("\"margin\": " + std::string(400, '7'))), "request.json: margin:",
                           "overflow");
  MOTIF_EXPECT_INPUT_ERROR(Motif("solve " + Request("\"margin\": 0." + std::string(400, '7'))),
                           "request.json: margin:", "limit of 64");
  MOTIF_EXPECT_INPUT_ERROR(Motif("solve " + Request("\"dt\": 1e20")), "request.json: dt:", "|x| <= 1e+15");
}

TEST_F(Parsers, HugeDemonstrationPositionsAreAnInputError) {
  std::string csv = "demo,t,object,px,py,pz,qw,qx,qy,qz\n";
  for (int d = 0; d < 3; ++d)
    for (int k = 0; k < 20; ++k)
      for (const char* o : {"a", "b"})
        csv += std::to_string(d) + "," + std::to_string(0.1 * k) + "," + o + "," +
               (d == 1 && k == 5 ? "1e308" : std::to_string(0.01 * k)) + ",0,0.8,1,0,0,0\n";
  MOTIF_EXPECT_INPUT_ERROR(Motif("learn " + Write("d.csv", csv) + " --l1 a --l2 b -o " + Path("p.json")),
                           "column 'px'", "kMaxCoordinate");
}

TEST_F(Parsers, DirectoryNamedAsAMeshIsAnInputError) {
  std::filesystem::create_directories(Path("x.stl"));
  MOTIF_EXPECT_INPUT_ERROR(
      Motif("inspect " + Urdf("<collision><geometry><mesh filename=\"x.stl\"/></geometry></collision>")),
      "link 'arm'", "<mesh filename>", "is a directory");
}

struct UrdfCase {
  const char* label;
  const char* link;   // inside <link name="arm">
  const char* joint;  // the <limit> of joint "shoulder" ("" for a good one)
  std::vector<const char*> expected;
};

TEST_F(Parsers, UrdfValuesUrdfdomOnlyLogsAreErrorsNamingLinkOrJoint) {
  const char* inertia = "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>";
  const std::vector<UrdfCase> cases = {
      {"mass nan", "<inertial><mass value=\"nan\"/>%I</inertial>", "", {"link 'arm'", "<mass value>", "'nan'"}},
      {"mass inf", "<inertial><mass value=\"inf\"/>%I</inertial>", "", {"link 'arm'", "<mass value>"}},
      {"mass abc", "<inertial><mass value=\"abc\"/>%I</inertial>", "", {"link 'arm'", "<mass value>", "'abc'"}},
      {"mass empty", "<inertial><mass value=\"\"/>%I</inertial>", "", {"link 'arm'", "<mass value>"}},
      {"negative mass", "<inertial><mass value=\"-1\"/>%I</inertial>", "", {"link 'arm'", "<mass value>", ">= 0"}},
      {"negative inertia",
       "<inertial><mass value=\"1\"/><inertia ixx=\"-1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>",
       "",
       {"link 'arm'", "<inertia ixx>", ">= 0"}},
      {"indefinite inertia",
       "<inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"5\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>",
       "",
       {"link 'arm'", "<inertia>", "positive semi-definite"}},
      {"inertia abc", "<inertial><mass value=\"1\"/><inertia ixx=\"abc\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>",
       "", {"link 'arm'", "<inertia ixx>"}},
      {"mesh scale of two", "<collision><geometry><mesh filename=\"m.stl\" scale=\"1 1\"/></geometry></collision>", "",
       {"link 'arm'", "<mesh scale>", "expected 3 numbers"}},
      {"empty mesh name", "<collision><geometry><mesh filename=\"\"/></geometry></collision>", "",
       {"link 'arm'", "<mesh filename>", "empty"}},
      {"box size nan", "<collision><geometry><box size=\"1 nan 1\"/></geometry></collision>", "",
       {"link 'arm'", "<box size>"}},
      {"collision origin abc", "<collision><origin xyz=\"0 abc 0\"/><geometry><sphere radius=\"0.1\"/></geometry></collision>",
       "", {"link 'arm'", "<origin xyz>"}},
      {"negative velocity", "", "<limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"-1\"/>",
       {"joint 'shoulder'", "<limit velocity>", ">= 0"}},
      {"limit nan", "", "<limit lower=\"nan\" upper=\"1\" effort=\"10\" velocity=\"1\"/>",
       {"joint 'shoulder'", "<limit lower>"}},
  };
  for (const UrdfCase& c : cases) {
    std::string link = c.link;
    if (const auto at = link.find("%I"); at != std::string::npos) link.replace(at, 2, inertia);
    const RunResult r = Motif("inspect " + Urdf(link, c.joint));
    SCOPED_TRACE(c.label);
    EXPECT_EQ(r.status, 2) << r.output;
    for (const char* part : c.expected) EXPECT_NE(r.output.find(part), std::string::npos) << part << " not in " << r.output;
  }
}

TEST_F(Parsers, PrimitiveFieldsOfTheDocumentedFormatAreValidated) {
  struct Case {
    const char* label;
    std::function<void(nlohmann::json&)> edit;
    const char* field;
  };
  const std::vector<Case> cases = {
      {"format tag", [](nlohmann::json& j) { j["format"] = "motif.primitive/2"; }, "'format'"},
      {"task frame", [](nlohmann::json& j) { j["task"]["frame"] = "L1"; }, "'task.frame'"},
      {"gmm dimensions", [](nlohmann::json& j) { j["gmm"]["dimensions"] = {"t", "x", "y", "z"}; }, "'gmm.dimensions'"},
      {"bic not an object", [](nlohmann::json& j) { j["bic"] = 3; }, "'bic'"},
      {"bic sizes", [](nlohmann::json& j) { j["bic"]["values"].erase(0); }, "'bic.values'"},
      {"negative covariance", [](nlohmann::json& j) { j["covariance"][3][1][1] = -0.01; }, "'covariance[3][1][1]'"},
      {"steps narrowing", [](nlohmann::json& j) { j["steps"] = 4294967396LL; }, "'steps'"},
      {"duration", [](nlohmann::json& j) { j["duration"] = 1e-9; }, "'duration'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.label);
    MOTIF_EXPECT_INPUT_ERROR(Motif("solve " + Request("", EditedPrimitive(c.edit))), c.field);
  }
}

TEST_F(Parsers, ByteOrderMarkKeepsTheDemoColumn) {
  // Three labelled demonstrations behind a UTF-8 BOM stay three (not one re-segmented recording).
  const std::string demos = "demos --scene " + Scene() + " --l1 cup_red --l2 cup_blue --count 3 --rate 30 -o ";
  ASSERT_EQ(Motif(demos + Path("plain.csv")).status, 0);
  const std::string bom = Write("bom.csv", "\xEF\xBB\xBF" + Read(Path("plain.csv")));
  const RunResult r = Motif("learn " + bom + " --l1 cup_red --l2 cup_blue --steps 30 -o " + Path("p.json"));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("from 3 demonstrations of"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("segmented"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace motif::hardening
