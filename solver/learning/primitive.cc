#include "solver/learning/primitive.h"

#include "model/error.h"

#include <Eigen/Cholesky>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace motif::learning {
namespace {

using nlohmann::json;

json Vector(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

json Matrix(const Eigen::MatrixXd& m) {
  json a = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) a.push_back(Vector(m.row(r).transpose()));
  return a;
}

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& expected) const {
    throw InputError(source_ + ": field '" + field + "': expected " + expected);
  }
  const json& Field(const json& obj, const std::string& key, const std::string& path) const {
    if (!obj.is_object() || !obj.contains(key)) Fail(path + key, "to be present");
    return obj.at(key);
  }
  double Number(const json& v, const std::string& field) const {
    if (!v.is_number()) Fail(field, "a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) Fail(field, "a finite number");
    return x;
  }
  Eigen::VectorXd Vec(const json& v, int n, const std::string& field) const {
    if (!v.is_array() || (n >= 0 && static_cast<int>(v.size()) != n))
      Fail(field, n >= 0 ? "an array of " + std::to_string(n) + " numbers" : "an array of numbers");
    Eigen::VectorXd out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = Number(v[i], field + "[" + std::to_string(i) + "]");
    return out;
  }
  Eigen::MatrixXd Mat(const json& v, int rows, int cols, const std::string& field) const {
    if (!v.is_array() || static_cast<int>(v.size()) != rows)
      Fail(field, std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers");
    Eigen::MatrixXd out(rows, cols);
    for (int r = 0; r < rows; ++r) out.row(r) = Vec(v[r], cols, field + "[" + std::to_string(r) + "]").transpose();
    return out;
  }
  Eigen::MatrixXd Covariance(const json& v, int d, const std::string& field, bool definite) const {
    const Eigen::MatrixXd S = Mat(v, d, d, field);
    if ((S - S.transpose()).cwiseAbs().maxCoeff() > 1e-9 * std::max(1.0, S.cwiseAbs().maxCoeff()))
      Fail(field, "a symmetric matrix");
    if (definite && Eigen::LLT<Eigen::MatrixXd>(S).info() != Eigen::Success) Fail(field, "a positive definite matrix");
    return 0.5 * (S + S.transpose());
  }

 private:
  std::string source_;
};

}  // namespace

Eigen::MatrixXd Primitive::StandardDeviation() const {
  Eigen::MatrixXd sd(steps(), dim());
  for (int k = 0; k < steps(); ++k) sd.row(k) = covariance[k].diagonal().cwiseMax(0.0).cwiseSqrt().transpose();
  return sd;
}

std::string FormatPrimitive(const Primitive& p) {
  json j;
  j["format"] = "motif.primitive/1";
  j["name"] = p.name;
  json task;
  task["linked_objects"]["L1"] = p.task.l1;
  if (!p.task.l2.empty()) task["linked_objects"]["L2"] = p.task.l2;
  task["frame"] = p.task.l2.empty() ? "world" : "L2";
  task["components"] = p.task.ComponentNames();
  if (p.task.polar) task["polar_axis"] = p.task.AxisName();
  if (!p.task.l2.empty() && p.task.l2_symmetry != Symmetry::kNone) task["l2_symmetry"] = SymmetryName(p.task.l2_symmetry);
  j["task"] = task;
  j["duration"] = p.duration;
  j["steps"] = p.steps();
  j["time"] = p.time;
  j["mean"] = Matrix(p.mean);
  json cov = json::array();
  for (const Eigen::MatrixXd& S : p.covariance) cov.push_back(Matrix(S));
  j["covariance"] = cov;
  json g;
  std::vector<std::string> dims = {"s"};
  for (const std::string& c : p.task.ComponentNames()) dims.push_back(c);
  g["dimensions"] = dims;
  g["weights"] = Vector(p.gmm.weights);
  g["means"] = json::array();
  g["covariances"] = json::array();
  for (int k = 0; k < p.gmm.components(); ++k) {
    g["means"].push_back(Vector(p.gmm.means[k]));
    g["covariances"].push_back(Matrix(p.gmm.covariances[k]));
  }
  j["gmm"] = g;
  j["demos"] = p.demos;
  if (!p.bic_components.empty()) {
    j["bic"]["components"] = p.bic_components;
    j["bic"]["values"] = p.bic_values;
  }
  return j.dump(2) + "\n";
}

void SavePrimitive(const Primitive& primitive, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(path + ": cannot write the primitive file");
  out << FormatPrimitive(primitive);
  if (!out) throw InputError(path + ": writing the primitive file failed");
}

Primitive ParsePrimitive(const std::string& json_text, const std::string& source) {
  json j;
  try {
    j = json::parse(json_text);
  } catch (const json::parse_error& e) {
    throw InputError(source + ": not valid JSON (" + e.what() + ")");
  }
  const Reader r(source);
  if (!j.is_object()) r.Fail("(top level)", "a JSON object");
  Primitive p;
  const json& name = r.Field(j, "name", "");
  if (!name.is_string()) r.Fail("name", "a string");
  p.name = name.get<std::string>();

  const json& task = r.Field(j, "task", "");
  const json& linked = r.Field(task, "linked_objects", "task.");
  const json& l1 = r.Field(linked, "L1", "task.linked_objects.");
  if (!l1.is_string() || l1.get<std::string>().empty()) r.Fail("task.linked_objects.L1", "an object name");
  p.task.l1 = l1.get<std::string>();
  if (linked.contains("L2") && !linked.at("L2").is_null()) {
    if (!linked.at("L2").is_string()) r.Fail("task.linked_objects.L2", "an object name or null");
    p.task.l2 = linked.at("L2").get<std::string>();
  }
  const json& comps = r.Field(task, "components", "task.");
  std::vector<std::string> names;
  if (comps.is_array())
    for (const json& c : comps) names.push_back(c.is_string() ? c.get<std::string>() : "?");
  const std::vector<std::string> position = {"x", "y", "z"};
  const std::vector<std::string> polar = {"x", "y", "z", "theta", "phi"};
  if (names == polar) {
    p.task.polar = true;
    const json& axis = r.Field(task, "polar_axis", "task.");
    const std::string a = axis.is_string() ? axis.get<std::string>() : "";
    if (a != "x" && a != "y" && a != "z") r.Fail("task.polar_axis", "\"x\", \"y\" or \"z\"");
    p.task.axis = a == "x" ? 0 : a == "y" ? 1 : 2;
  } else if (names != position) {
    r.Fail("task.components", "[\"x\", \"y\", \"z\"] or [\"x\", \"y\", \"z\", \"theta\", \"phi\"]");
  }
  if (task.contains("l2_symmetry")) {
    const json& sym = task.at("l2_symmetry");
    if (!sym.is_string() || (sym != "none" && sym != "axial" && sym != "spherical"))
      r.Fail("task.l2_symmetry", "\"none\", \"axial\" or \"spherical\"");
    p.task.l2_symmetry = ParseSymmetry(sym.get<std::string>(), "task.l2_symmetry");
  }
  const int d = p.task.dim();

  p.duration = r.Number(r.Field(j, "duration", ""), "duration");
  if (!(p.duration > 0.0)) r.Fail("duration", "a positive number of seconds");
  // Integers are range-checked before narrowing (2^32 + 100 must not become 100).
  auto integer_in = [](const json& v, long long lo, long long hi) {
    if (v.is_number_unsigned()) return v.get<unsigned long long>() <= static_cast<unsigned long long>(hi);
    return v.is_number_integer() && v.get<long long>() >= lo && v.get<long long>() <= hi;
  };
  const json& steps_json = r.Field(j, "steps", "");
  if (!integer_in(steps_json, 2, 1000000) || steps_json.get<long long>() < 2) r.Fail("steps", "an integer in [2, 1000000]");
  const int n = static_cast<int>(steps_json.get<long long>());
  const Eigen::VectorXd time = r.Vec(r.Field(j, "time", ""), n, "time");
  for (int k = 0; k < n; ++k) {
    if (time[k] < 0.0 || time[k] > 1.0 || (k > 0 && time[k] < time[k - 1]))
      r.Fail("time[" + std::to_string(k) + "]", "non-decreasing normalised times in [0, 1]");
    p.time.push_back(time[k]);
  }
  p.mean = r.Mat(r.Field(j, "mean", ""), n, d, "mean");
  const json& cov = r.Field(j, "covariance", "");
  if (!cov.is_array() || static_cast<int>(cov.size()) != n)
    r.Fail("covariance", std::to_string(n) + " matrices of " + std::to_string(d) + "×" + std::to_string(d));
  for (int k = 0; k < n; ++k)
    p.covariance.push_back(r.Covariance(cov[k], d, "covariance[" + std::to_string(k) + "]", false));

  const json& g = r.Field(j, "gmm", "");
  const json& weights = r.Field(g, "weights", "gmm.");
  if (!weights.is_array() || weights.empty()) r.Fail("gmm.weights", "a non-empty array of numbers");
  const int K = static_cast<int>(weights.size());
  p.gmm.weights = r.Vec(weights, K, "gmm.weights");
  if (p.gmm.weights.minCoeff() < 0.0 || std::abs(p.gmm.weights.sum() - 1.0) > 1e-6)
    r.Fail("gmm.weights", "non-negative weights summing to 1");
  const json& means = r.Field(g, "means", "gmm.");
  const json& covs = r.Field(g, "covariances", "gmm.");
  if (!means.is_array() || static_cast<int>(means.size()) != K)
    r.Fail("gmm.means", std::to_string(K) + " vectors of " + std::to_string(d + 1) + " numbers");
  if (!covs.is_array() || static_cast<int>(covs.size()) != K)
    r.Fail("gmm.covariances", std::to_string(K) + " matrices of " + std::to_string(d + 1) + "×" + std::to_string(d + 1));
  for (int k = 0; k < K; ++k) {
    p.gmm.means.push_back(r.Vec(means[k], d + 1, "gmm.means[" + std::to_string(k) + "]"));
    p.gmm.covariances.push_back(r.Covariance(covs[k], d + 1, "gmm.covariances[" + std::to_string(k) + "]", true));
  }
  const json& demos = r.Field(j, "demos", "");
  if (!integer_in(demos, 1, 1000000000) || demos.get<long long>() < 1) r.Fail("demos", "an integer in [1, 10^9]");
  p.demos = static_cast<int>(demos.get<long long>());
  if (j.contains("bic") && j["bic"].is_object()) {
    const json& b = j["bic"];
    if (b.contains("components") && b.contains("values") && b["components"].is_array() && b["values"].is_array() &&
        b["components"].size() == b["values"].size()) {
      for (std::size_t i = 0; i < b["components"].size(); ++i) {
        if (!integer_in(b["components"][i], 1, 1000000) || !b["values"][i].is_number()) break;
        p.bic_components.push_back(b["components"][i].get<int>());
        p.bic_values.push_back(b["values"][i].get<double>());
      }
    }
  }
  return p;
}

Primitive LoadPrimitive(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the primitive file");
  std::ostringstream text;
  text << in.rdbuf();
  return ParsePrimitive(text.str(), path);
}

}  // namespace motif::learning
