// Perception in the executed state chart (service/execute.h PerceptionOptions): the controller
// knows the objects from the head camera and the object memory, not from the simulator. An
// occluded L2 loses confidence but not its place and the stack still succeeds; a shaken object
// becomes L1 and is the one moved.
#include "service/execute.h"

#include "model/json_input.h"
#include "service/movement_request.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

namespace motif {
namespace {

using nlohmann::json;

std::string SourcePath(const std::string& rel) { return std::string(MOTIF_SOURCE_DIR) + "/" + rel; }

// stack_left with `extra` objects appended to its scene.
MovementRequest StackRequest(const json& extra = json::array()) {
  MovementRequest r = LoadRequest(SourcePath("service/requests/stack_left.json"));
  json scene = LoadJsonFile(SourcePath("model/assets/scenes/stack_left.json"), "scene");
  for (const json& o : extra) scene["objects"].push_back(o);
  r.scene = ParseScene(scene.dump(), "stack_left + test objects");
  return r;
}

json RunLeft(const MovementRequest& r, const ExecuteOptions& o) {
  const StateChart chart = LoadChart(ShippedChartPath("left"));
  return ExecuteChart(r, chart, MeanViaPoints(*BuildSession(r)), o);
}

double At(const json& timeline, const std::string& name, double t) {
  const json& ts = timeline["t"];
  std::size_t k = 0;
  while (k + 1 < ts.size() && ts[k + 1].get<double>() <= t) ++k;
  return timeline[name][k].get<double>();
}

TEST(PerceptionExecution, OccludedL2LosesConfidenceIsNotLostAndTheStackSucceeds) {
  // A box parked on the far right of the table, visible; from 1.1 s to 2.9 s (the robot
  // approaches and reaches L1) it hangs between the head camera and L2 (cup_blue).
  const json screen = json::parse(R"({"name": "screen", "mass": 0.3, "pose": {"xyz": [0.78, -0.32, 0.75]},
      "shapes": [{"type": "box", "size": [0.06, 0.14, 0.14], "pose": {"xyz": [0.0, 0.0, 0.07]}}]})");
  const MovementRequest r = StackRequest(json::array({screen}));
  ExecuteOptions o;
  o.perception.enabled = true;
  o.occlusions.push_back({"screen", "cup_blue", 1.1, 2.9});
  const json out = RunLeft(r, o);
  ASSERT_TRUE(out["perception"].is_object()) << out.dump(1);
  const json& p = out["perception"];
  const json& blue = p["objects"]["cup_blue"];
  std::printf("cup_blue: confidence %.3f before the occlusion, %.3f at its end, min %.3f, final %.3f; lost %d; "
              "estimate error %.2f mm; %s\n",
              At(p["timeline"], "cup_blue", 1.05), At(p["timeline"], "cup_blue", 2.85), blue["min_confidence"].get<double>(),
              blue["confidence"].get<double>(), blue["lost"].get<bool>(), 1000 * blue["estimate_error_m"].get<double>(),
              out["message"].get<std::string>().c_str());
  EXPECT_EQ(p["linked"], json({"cup_red", "cup_blue"}));
  const double before = At(p["timeline"], "cup_blue", 1.05), hidden = At(p["timeline"], "cup_blue", 2.85);
  EXPECT_GT(before, 0.85);
  // 1.8 s unseen at a decay of 0.3/s: a factor of about 0.58.
  EXPECT_LT(hidden, 0.7 * before) << "the occluder hid cup_blue";
  EXPECT_FALSE(blue["lost"].get<bool>()) << "an occluded object is not lost";
  EXPECT_GT(blue["confidence"].get<double>(), hidden) << "seen again";
  EXPECT_LT(blue["estimate_error_m"].get<double>(), 0.005);
  EXPECT_TRUE(out["success"].get<bool>()) << out["message"];
  EXPECT_LT(out["placement_error_m"].get<double>(), 0.01);
}

TEST(PerceptionExecution, ShakenObjectBecomesL1AndIsTheOneMoved) {
  const MovementRequest r = StackRequest();
  ExecuteOptions o;
  o.perception.enabled = true;
  o.perception.excite.emplace_back("cup_blue", 1.0);  // the tutor shakes the blue cup (saliency 0.7 < red 0.9)
  const json out = RunLeft(r, o);
  ASSERT_TRUE(out["perception"].is_object()) << out.dump(1);
  EXPECT_EQ(out["perception"]["linked"], json({"cup_blue", "cup_red"}));
  EXPECT_EQ(out["perception"]["attention"]["L1"], "cup_blue");
  // The blue cup was moved onto the red one; the red one stayed where it was.
  const json& poses = out["final_object_poses"];
  const double bx = poses["cup_blue"]["xyz"][0], by = poses["cup_blue"]["xyz"][1], bz = poses["cup_blue"]["xyz"][2];
  const double rx = poses["cup_red"]["xyz"][0], ry = poses["cup_red"]["xyz"][1], rz = poses["cup_red"]["xyz"][2];
  std::printf("after the shake: cup_blue at (%.3f, %.3f, %.3f), cup_red at (%.3f, %.3f, %.3f); %s\n", bx, by, bz, rx, ry, rz,
              out["message"].get<std::string>().c_str());
  EXPECT_NEAR(rx, 0.42, 0.01);
  EXPECT_NEAR(ry, 0.22, 0.01);
  EXPECT_NEAR(std::hypot(bx - rx, by - ry), 0.0, 0.01);
  EXPECT_GT(bz, rz + 0.01);
  EXPECT_TRUE(out["success"].get<bool>()) << out["message"];
  bool grasped_blue = false;
  for (const json& e : out["chart_events"])
    if (e["type"] == "grasp_closed" && e["object"] == "cup_blue") grasped_blue = true;
  EXPECT_TRUE(grasped_blue);
}

}  // namespace
}  // namespace motif
