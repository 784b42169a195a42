#include "solver/learning/primitive.h"

#include "model/error.h"
#include "model/input_limits.h"
#include "model/json_input.h"
#include "model/safe_io.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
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
  // A finite number with |x| <= limit (input_limits.h).
  double Number(const json& v, const std::string& field, double limit = motif::limits::kMaxJsonNumber) const {
    if (!v.is_number()) Fail(field, "a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) Fail(field, "a finite number");
    if (std::abs(x) > limit) Fail(field, "a number with |x| <= " + Short(limit) + ", got " + Short(x));
    return x;
  }
  Eigen::VectorXd Vec(const json& v, int n, const std::string& field,
                      double limit = motif::limits::kMaxJsonNumber) const {
    if (!v.is_array() || (n >= 0 && static_cast<int>(v.size()) != n))
      Fail(field, n >= 0 ? "an array of " + std::to_string(n) + " numbers" : "an array of numbers");
    Eigen::VectorXd out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = Number(v[i], field + "[" + std::to_string(i) + "]", limit);
    return out;
  }
  Eigen::MatrixXd Mat(const json& v, int rows, int cols, const std::string& field,
                      double limit = motif::limits::kMaxJsonNumber) const {
    if (!v.is_array() || static_cast<int>(v.size()) != rows)
      Fail(field, std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers");
    Eigen::MatrixXd out(rows, cols);
    for (int r = 0; r < rows; ++r)
      out.row(r) = Vec(v[r], cols, field + "[" + std::to_string(r) + "]", limit).transpose();
    return out;
  }
  // Symmetric, entries |x| <= kMaxVariance; positive definite (`definite`) or semi-definite.
  Eigen::MatrixXd Covariance(const json& v, int d, const std::string& field, bool definite) const {
    const Eigen::MatrixXd S = Mat(v, d, d, field, motif::limits::kMaxVariance);
    if ((S - S.transpose()).cwiseAbs().maxCoeff() > 1e-9 * std::max(1.0, S.cwiseAbs().maxCoeff()))
      Fail(field, "a symmetric matrix");
    for (int i = 0; i < d && !definite; ++i)  // (definite: the Cholesky test below says it)
      if (S(i, i) < 0.0)
        Fail(field + "[" + std::to_string(i) + "][" + std::to_string(i) + "]",
             "a variance >= 0, got " + Short(S(i, i)));
    if (definite && Eigen::LLT<Eigen::MatrixXd>(S).info() != Eigen::Success) Fail(field, "a positive definite matrix");
    if (!definite) {
      const Eigen::MatrixXd sym = 0.5 * (S + S.transpose());
      const double min_eig =
          Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(sym, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
      if (min_eig < -1e-9 * std::max(1e-12, S.cwiseAbs().maxCoeff()))
        Fail(field, "a positive semi-definite matrix, got an eigenvalue of " + Short(min_eig));
    }
    return 0.5 * (S + S.transpose());
  }
  // An integer in [lo, hi] (checked before any narrowing).
  long long Integer(const json& v, const std::string& field, long long lo, long long hi) const {
    if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi)
      Fail(field, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v.get<long long>();
  }
  static std::string Short(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", x);
    return buf;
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
  WriteFileAtomic(path, FormatPrimitive(primitive), "primitive file");
}

Primitive ParsePrimitive(const std::string& json_text, const std::string& source) {
  json j;
  try {
    j = ParseJson(json_text, source);
  } catch (const InputError& e) {
    const std::string what = e.what();
    throw InputError(source + ": not valid JSON (" +
                     (what.rfind(source + ": ", 0) == 0 ? what.substr(source.size() + 2) : what) + ")");
  }
  return ParsePrimitive(j, source);
}

Primitive ParsePrimitive(const json& j, const std::string& source) {
  const Reader r(source);
  namespace lim = motif::limits;
  if (!j.is_object()) r.Fail("(top level)", "a JSON object");
  const json& format = r.Field(j, "format", "");
  if (!format.is_string() || format.get<std::string>() != "motif.primitive/1")
    r.Fail("format", "\"motif.primitive/1\"");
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
  const json& frame = r.Field(task, "frame", "task.");
  const std::string expected_frame = p.task.l2.empty() ? "world" : "L2";
  if (!frame.is_string() || frame.get<std::string>() != expected_frame)
    r.Fail("task.frame", "\"" + expected_frame + "\" (" +
                             (p.task.l2.empty() ? std::string("no L2 given") : "L2 is '" + p.task.l2 + "'") + ")");

  p.duration = r.Number(r.Field(j, "duration", ""), "duration");
  if (!(p.duration >= lim::kMinDuration && p.duration <= lim::kMaxDuration))
    r.Fail("duration", "a number of seconds in [" + Reader::Short(lim::kMinDuration) + ", " +
                           Reader::Short(lim::kMaxDuration) + "] (limits::kMinDuration, kMaxDuration)");
  const int n = static_cast<int>(r.Integer(r.Field(j, "steps", ""), "steps", 2, lim::kMaxPrimitiveSteps));
  const Eigen::VectorXd time = r.Vec(r.Field(j, "time", ""), n, "time");
  for (int k = 0; k < n; ++k) {
    if (time[k] < 0.0 || time[k] > 1.0 || (k > 0 && time[k] < time[k - 1]))
      r.Fail("time[" + std::to_string(k) + "]", "non-decreasing normalised times in [0, 1]");
    p.time.push_back(time[k]);
  }
  p.mean = r.Mat(r.Field(j, "mean", ""), n, d, "mean", lim::kMaxCoordinate);
  const json& cov = r.Field(j, "covariance", "");
  if (!cov.is_array() || static_cast<int>(cov.size()) != n)
    r.Fail("covariance", std::to_string(n) + " matrices of " + std::to_string(d) + "×" + std::to_string(d));
  for (int k = 0; k < n; ++k)
    p.covariance.push_back(r.Covariance(cov[k], d, "covariance[" + std::to_string(k) + "]", false));

  const json& g = r.Field(j, "gmm", "");
  const json& dims = r.Field(g, "dimensions", "gmm.");
  std::vector<std::string> expected_dims = {"s"};
  for (const std::string& c : p.task.ComponentNames()) expected_dims.push_back(c);
  if (dims != json(expected_dims)) r.Fail("gmm.dimensions", json(expected_dims).dump());
  const json& weights = r.Field(g, "weights", "gmm.");
  if (!weights.is_array() || weights.empty() || weights.size() > static_cast<std::size_t>(lim::kMaxComponents))
    r.Fail("gmm.weights", "an array of 1 to " + std::to_string(lim::kMaxComponents) +
                              " numbers (limits::kMaxComponents)");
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
    p.gmm.means.push_back(r.Vec(means[k], d + 1, "gmm.means[" + std::to_string(k) + "]", lim::kMaxCoordinate));
    p.gmm.covariances.push_back(r.Covariance(covs[k], d + 1, "gmm.covariances[" + std::to_string(k) + "]", true));
  }
  p.demos = static_cast<int>(r.Integer(r.Field(j, "demos", ""), "demos", 1, lim::kMaxCsvRows));
  if (j.contains("bic")) {
    const json& b = j["bic"];
    if (!b.is_object()) r.Fail("bic", "an object {\"components\": [...], \"values\": [...]}");
    const json& bc = r.Field(b, "components", "bic.");
    const json& bv = r.Field(b, "values", "bic.");
    if (!bc.is_array() || bc.size() > static_cast<std::size_t>(lim::kMaxComponents))
      r.Fail("bic.components", "an array of at most " + std::to_string(lim::kMaxComponents) + " integers");
    if (!bv.is_array() || bv.size() != bc.size())
      r.Fail("bic.values", "an array of " + std::to_string(bc.size()) + " numbers (one per bic.components entry)");
    for (std::size_t i = 0; i < bc.size(); ++i) {
      const std::string at = "[" + std::to_string(i) + "]";
      p.bic_components.push_back(static_cast<int>(r.Integer(bc[i], "bic.components" + at, 1, lim::kMaxComponents)));
      p.bic_values.push_back(r.Number(bv[i], "bic.values" + at));
    }
  }
  return p;
}

Primitive LoadPrimitive(const std::string& path) {
  return ParsePrimitive(ReadInputFile(path, "primitive file"), path);
}

}  // namespace motif::learning
