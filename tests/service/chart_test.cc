// The state-chart format (service/chart.h): the shipped charts load, and each kind of
// malformed chart is rejected with a message naming what is wrong.
#include "service/chart.h"

#include "model/error.h"
#include "service/execute.h"
#include "service/movement_request.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace motif {
namespace {

using nlohmann::json;

// The shipped left chart as JSON, to break in the tests.
json Shipped(const std::string& name) {
  std::FILE* f = std::fopen(ShippedChartPath(name).c_str(), "r");
  EXPECT_NE(f, nullptr);
  std::string text;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  std::fclose(f);
  return json::parse(text);
}

std::string Rejection(const json& j) {
  try {
    ParseChart(j, "bad.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(Chart, ShippedChartsLoad) {
  for (const char* name : {"left", "right", "bimanual"}) {
    const StateChart c = LoadChart(ShippedChartPath(name));
    EXPECT_EQ(c.name, name);
    EXPECT_EQ(c.Leaf(c.initial), "approach");
    EXPECT_EQ(c.Imitation().optimise_on_entering, "approach");
    EXPECT_EQ(c.node("approach").via, (std::vector<std::string>{"lift", "pregrasp"}));
    EXPECT_EQ(c.node("reach").via, std::vector<std::string>{"grasp"});
    EXPECT_EQ(c.node("reach").parent, "prepare");
  }
  EXPECT_EQ(LoadChart(ShippedChartPath("right")).hands.at("L1"), "right");
  const StateChart b = LoadChart(ShippedChartPath("bimanual"));
  EXPECT_EQ(b.hands.at("L2"), "right");
  EXPECT_EQ(b.node("grasp_l2").objects, std::vector<std::string>{"L2"});
}

TEST(Chart, UnknownNodeInATransitionIsNamed) {
  json j = Shipped("left");
  j["nodes"]["grasp"]["transitions"][0]["to"] = "imitat";
  const std::string m = Rejection(j);
  EXPECT_NE(m.find("node \"grasp\""), std::string::npos) << m;
  EXPECT_NE(m.find("unknown node \"imitat\""), std::string::npos) << m;
}

TEST(Chart, UnknownEventIsNamed) {
  json j = Shipped("left");
  j["nodes"]["reach"]["transitions"][0]["event"] = "touched";
  const std::string m = Rejection(j);
  EXPECT_NE(m.find("node \"reach\""), std::string::npos) << m;
  EXPECT_NE(m.find("unknown event \"touched\""), std::string::npos) << m;
}

TEST(Chart, UnknownTaskAndPrimitiveAreNamed) {
  json j = Shipped("left");
  j["nodes"]["reach"]["tasks"] = {"hand_position", "elbow_height"};
  std::string m = Rejection(j);
  EXPECT_NE(m.find("node \"reach\": unknown task \"elbow_height\""), std::string::npos) << m;
  j = Shipped("left");
  j["nodes"]["retract"]["primitive"] = "retreat";
  m = Rejection(j);
  EXPECT_NE(m.find("node \"retract\": unknown primitive \"retreat\""), std::string::npos) << m;
}

TEST(Chart, UnreachableNodeIsNamed) {
  json j = Shipped("left");
  j["nodes"]["wave"] = {{"primitive", "hold"}, {"duration", 1.0}, {"transitions", {{{"event", "timeout"}, {"after", 1.0}, {"to", "done"}}}}};
  const std::string m = Rejection(j);
  EXPECT_NE(m.find("node \"wave\" is unreachable"), std::string::npos) << m;
}

TEST(Chart, MissingOrUnknownInitialNodeIsNamed) {
  json j = Shipped("left");
  j.erase("initial");
  std::string m = Rejection(j);
  EXPECT_NE(m.find("missing initial node"), std::string::npos) << m;
  j = Shipped("left");
  j["initial"] = "start";
  m = Rejection(j);
  EXPECT_NE(m.find("unknown node \"start\""), std::string::npos) << m;
  j = Shipped("left");
  j["nodes"]["prepare"].erase("initial");
  m = Rejection(j);
  EXPECT_NE(m.find("node \"prepare\": composite node without \"initial\""), std::string::npos) << m;
}

TEST(Chart, OtherMistakesAreNamed) {
  json j = Shipped("left");
  j["nodes"]["imitate"]["optimise_on_entering"] = "walk";
  EXPECT_NE(Rejection(j).find("unknown node \"walk\""), std::string::npos);
  j = Shipped("left");
  j["nodes"]["reach"]["objects"] = {"L2"};
  EXPECT_NE(Rejection(j).find("\"L2\" has no hand"), std::string::npos);
  j = Shipped("left");
  j["nodes"]["reach"]["transitions"][1].erase("after");  // its timeout
  EXPECT_NE(Rejection(j).find("a timeout needs \"after\""), std::string::npos);
  j = Shipped("left");
  j["nodes"]["done"]["primitive"] = "hold";
  j["nodes"]["reach_failed"]["primitive"] = "hold";
  j["nodes"]["imitation_failed"]["primitive"] = "hold";
  EXPECT_NE(Rejection(j).find("no node with \"primitive\": \"final\""), std::string::npos);
  j = Shipped("left");
  j["nodes"]["reach"]["speed"] = 2;
  EXPECT_NE(Rejection(j).find("node \"reach\": unknown field \"speed\""), std::string::npos);
  EXPECT_NE(Rejection(json::array()).find("expected a JSON object"), std::string::npos);
}

// A reach too short to get to the grasp is predicted as critical (unreachable target) when the
// request is due: without confirmation the run holds and ends failed, saying why; confirmed
// (--yes) it goes on. The prediction comes before the first control step, with the predicted
// start state.
TEST(ChartExecution, CriticalPredictionNeedsConfirmation) {
  const MovementRequest request = LoadRequest(std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack_left.json");
  json j = Shipped("left");
  j["nodes"]["approach"]["duration"] = 0.2;
  j["nodes"]["reach"]["duration"] = 0.2;
  const StateChart chart = ParseChart(j, "short_reach.json");
  auto session = BuildSession(request);
  const Eigen::MatrixXd mean = MeanViaPoints(*session);
  for (bool confirm : {false, true}) {
    ExecuteOptions o;
    o.confirm_critical = confirm;
    ChartHooks hooks;
    double requested_at = -1.0;
    Eigen::VectorXd predicted;
    hooks.on_request = [&](const MovementRequest&, const Eigen::VectorXd& q, double t) {
      requested_at = t;
      predicted = q;
      return json{{"seen", true}};
    };
    const json out = ExecuteChart(request, chart, mean, o, hooks);
    EXPECT_EQ(requested_at, 0.0);
    EXPECT_EQ(predicted.size(), session->model->nq());
    const json* prediction = nullptr;
    const json* confirmation = nullptr;
    for (const json& e : out["chart_events"]) {
      if (e["type"] == "prediction") prediction = &e;
      if (e["type"] == "confirmation") confirmation = &e;
    }
    ASSERT_NE(prediction, nullptr);
    ASSERT_TRUE((*prediction)["critical"].is_string());
    EXPECT_NE((*prediction)["critical"].get<std::string>().find("unreachable target"), std::string::npos);
    EXPECT_EQ((*prediction)["seen"], true);  // the hook's fields are merged
    ASSERT_NE(confirmation, nullptr);
    EXPECT_EQ((*confirmation)["confirmed"], confirm);
    EXPECT_FALSE(out["success"].get<bool>());  // the short reach misses the grasp either way
    if (!confirm) {
      EXPECT_NE(out["message"].get<std::string>().find("critical prediction not confirmed"), std::string::npos)
          << out["message"];
      EXPECT_EQ(out["sim_time_s"].get<double>(), 0.0);  // nothing moved
    } else {
      EXPECT_GT(out["sim_time_s"].get<double>(), 0.3);
    }
  }
}

}  // namespace
}  // namespace motif
