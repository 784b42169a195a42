// Primitive JSON: exact field names, round trip, validation messages.
#include "model/error.h"
#include "solver/learning/primitive.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <functional>
#include <filesystem>

namespace motif::learning {
namespace {

Primitive Example(bool polar) {
  Primitive p;
  p.name = "stack";
  p.task.l1 = "cup_red";
  p.task.l2 = polar ? "box" : "cup_blue";
  p.task.polar = polar;
  p.task.axis = 0;
  p.duration = 2.75;
  p.demos = 7;
  const int n = 4, d = p.task.dim();
  p.mean.resize(n, d);
  for (int k = 0; k < n; ++k) {
    p.time.push_back(k / 3.0);
    for (int c = 0; c < d; ++c) p.mean(k, c) = 0.1 * k + 0.01 * c + 1.0 / 3.0;
    Eigen::MatrixXd S = Eigen::MatrixXd::Identity(d, d) * (1e-4 * (k + 1));
    S(0, 1) = S(1, 0) = 1e-5;
    p.covariance.push_back(S);
  }
  p.gmm.weights = Eigen::Vector2d(0.25, 0.75);
  for (int k = 0; k < 2; ++k) {
    p.gmm.means.push_back(Eigen::VectorXd::Constant(d + 1, 0.3 * k + 0.1));
    p.gmm.covariances.push_back(Eigen::MatrixXd::Identity(d + 1, d + 1) * (0.01 + k));
  }
  p.bic_components = {1, 2};
  p.bic_values = {-10.5, -12.25};
  return p;
}

std::string ErrorOf(const std::string& text) {
  try {
    ParsePrimitive(text, "p.json");
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

TEST(Primitive, HasExactlyTheDocumentedFields) {
  const nlohmann::json j = nlohmann::json::parse(FormatPrimitive(Example(false)));
  for (const char* key : {"name", "task", "duration", "steps", "time", "mean", "covariance", "gmm", "demos"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["task"]["linked_objects"]["L1"], "cup_red");
  EXPECT_EQ(j["task"]["linked_objects"]["L2"], "cup_blue");
  EXPECT_EQ(j["task"]["components"], nlohmann::json::array({"x", "y", "z"}));
  EXPECT_EQ(j["steps"], 4);
  EXPECT_EQ(j["time"].size(), 4u);
  EXPECT_EQ(j["mean"].size(), 4u);
  EXPECT_EQ(j["mean"][0].size(), 3u);
  EXPECT_EQ(j["covariance"][0].size(), 3u);
  EXPECT_EQ(j["covariance"][0][0].size(), 3u);
  EXPECT_EQ(j["gmm"]["weights"].size(), 2u);
  EXPECT_EQ(j["gmm"]["means"][0].size(), 4u);
  EXPECT_EQ(j["gmm"]["covariances"][1].size(), 4u);
  EXPECT_EQ(j["demos"], 7);
}

TEST(Primitive, SaveAndLoadRoundTripExactly) {
  for (bool polar : {false, true}) {
    const Primitive p = Example(polar);
    const std::string path = (std::filesystem::temp_directory_path() / "motif_primitive_test.json").string();
    SavePrimitive(p, path);
    const Primitive q = LoadPrimitive(path);
    std::remove(path.c_str());
    EXPECT_EQ(q.name, p.name);
    EXPECT_EQ(q.task.l1, p.task.l1);
    EXPECT_EQ(q.task.l2, p.task.l2);
    EXPECT_EQ(q.task.polar, polar);
    EXPECT_EQ(q.task.axis, polar ? 0 : 2);
    EXPECT_EQ(q.duration, p.duration);
    EXPECT_EQ(q.time, p.time);
    EXPECT_EQ(q.mean, p.mean);  // shortest round-trip numbers: bit-exact
    for (int k = 0; k < p.steps(); ++k) EXPECT_EQ(q.covariance[k], p.covariance[k]);
    EXPECT_EQ(q.gmm.weights, p.gmm.weights);
    EXPECT_EQ(q.gmm.means[1], p.gmm.means[1]);
    EXPECT_EQ(q.gmm.covariances[1], p.gmm.covariances[1]);
    EXPECT_EQ(q.demos, p.demos);
    EXPECT_EQ(q.bic_components, p.bic_components);
    EXPECT_EQ(q.bic_values, p.bic_values);
    EXPECT_NEAR(q.StandardDeviation()(3, 0), 0.02, 1e-12);
  }
}

TEST(Primitive, WorldFrameWhenThereIsNoL2) {
  Primitive p = Example(false);
  p.task.l2.clear();
  const std::string text = FormatPrimitive(p);
  EXPECT_EQ(nlohmann::json::parse(text)["task"]["frame"], "world");
  EXPECT_TRUE(ParsePrimitive(text, "w.json").task.l2.empty());
}

TEST(Primitive, InvalidFilesNameTheField) {
  const nlohmann::json good = nlohmann::json::parse(FormatPrimitive(Example(false)));
  auto with = [&](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = good;
    edit(j);
    return j.dump();
  };
  EXPECT_NE(ErrorOf("{").find("not valid JSON"), std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& j) { j.erase("mean"); })).find("'mean'"), std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& j) { j["steps"] = 5; })).find("'time'"), std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& j) { j["mean"][2] = {1, 2}; })).find("'mean[2]'"), std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& j) { j["time"][1] = 2.0; })).find("'time[1]'"), std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& j) { j["covariance"][1][0][1] = 5.0; })).find("symmetric"), std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& j) { j["gmm"]["weights"] = {0.5, 0.6}; })).find("summing to 1"), std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& j) { j["gmm"]["covariances"][0][0][0] = -1.0; })).find("positive definite"),
            std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& j) { j["task"]["components"] = {"x", "q"}; })).find("'task.components'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& j) { j["demos"] = 0; })).find("'demos'"), std::string::npos);
  EXPECT_NE(ErrorOf(with([](auto& j) { j["duration"] = "long"; })).find("'duration'"), std::string::npos);
  EXPECT_THROW(LoadPrimitive("/nonexistent/primitive.json"), InputError);
}

}  // namespace
}  // namespace motif::learning
