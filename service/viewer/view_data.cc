#include "service/viewer/view_data.h"

#include "model/error.h"
#include "model/json_input.h"
#include "model/kinematics.h"
#include "service/viewer/view_parts.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

namespace motif::viewer {
namespace {

using namespace parts;
namespace fs = std::filesystem;

std::string ShippedRequestDirectory() { return MOTIF_REQUEST_DIR; }

bool IsSolveResult(const json& j) {
  return j.is_object() && j.contains("status") && j.contains("name") && (j.contains("trajectory") || j.contains("message"));
}

bool IsRecord(const json& j) { return j.is_object() && j.value("format", std::string()) == "motif-execution-record"; }

// True if `body` hangs (through any chain) from a robot body: an object carried by a hand.
bool CarriedInModel(const Model& model, int body) {
  for (int b = model.body(body).parent; b > 0; b = model.body(b).parent)
    if (!model.body(b).is_object) return true;
  return false;
}

}  // namespace

std::vector<int> DecimateTimes(const std::vector<double>& times, int max_frames, double max_rate) {
  const int n = static_cast<int>(times.size());
  if (n == 0) return {};
  const double duration = times.back() - times.front();
  int frames = std::max(2, max_frames);
  if (std::isfinite(max_rate) && max_rate > 0)
    frames = std::min<double>(frames, std::max(2.0, std::floor(duration * max_rate) + 1));
  std::vector<int> out;
  if (n <= frames) {
    for (int i = 0; i < n; ++i) out.push_back(i);
    return out;
  }
  int i = 0;
  for (int k = 0; k < frames; ++k) {
    const double target = times.front() + duration * k / (frames - 1);
    while (i + 1 < n && std::abs(times[i + 1] - target) <= std::abs(times[i] - target)) ++i;
    if (k == frames - 1) i = n - 1;
    if (out.empty() || i > out.back()) out.push_back(i);
  }
  return out;
}

json ViewDataFromResult(const json& result, const std::string& source, const MovementRequest& request,
                        const ViewOptions& options) {
  if (!result.is_object()) throw InputError(source + ": expected a motif solve result (a JSON object)");
  if (!result.contains("trajectory")) {
    throw InputError(source + ": the result has no trajectory (status \"" + result.value("status", std::string("?")) +
                     "\": " + result.value("message", std::string("")) + ")");
  }
  const json& traj = result.at("trajectory");
  const std::string wt = Where(source, "\"trajectory\"");
  const std::vector<double> t = Times(Field(traj, "t", wt), wt + ": \"t\"");
  const std::vector<std::string> joints = Strings(Field(traj, "joints", wt), wt + ": \"joints\"");
  const int n = static_cast<int>(t.size());
  const Eigen::MatrixXd Q = Rows(Field(traj, "q", wt), n, static_cast<int>(joints.size()), wt + ": \"q\"");

  auto session = BuildSession(request);
  Model& model = *session->model;
  CheckJoints(model, joints, wt + ": \"joints\"", request.source);

  const int l1 = session->links->body(0), l2 = session->links->body(1);
  DrawnScene scene = DrawScene(model, request, l1, l2, [&](int b) { return CarriedInModel(model, b); });
  std::vector<std::string>& warnings = scene.warnings;
  const double start_gap = (Q.row(0).transpose() - session->q_start).cwiseAbs().maxCoeff();
  if (start_gap > 1e-3)
    warnings.push_back("the result starts " + std::to_string(start_gap) + " rad away from the start of request '" +
                       request.source + "': was it solved from another request?");

  // Poses over the kept frames (the carried object moves with the hand through the body schema).
  const std::vector<int> frames = DecimateTimes(t, options.max_frames, options.max_rate);
  Data data(model);
  std::vector<std::vector<Iso3>> X(scene.body.size());
  for (int f : frames) {
    ForwardKinematics(model, data, Q.row(f).transpose());
    for (std::size_t i = 0; i < scene.body.size(); ++i) X[i].push_back(data.X_WB[scene.body[i]]);
  }
  json bodies = scene.bodies;
  const json tracks = Tracks(X, bodies);
  json frame_t = json::array();
  for (int f : frames) frame_t.push_back(Round(t[f], 4));

  json out{{"format", "motif-view 1"},
           {"name", result.value("name", request.name)},
           {"kind", "solve"},
           {"source", source},
           {"bodies", bodies},
           {"meshes", scene.meshes},
           {"frames", {{"t", frame_t}, {"poses", tracks}}}};

  // Summary lines for the info panel.
  auto number = [&](const char* k, int digits) {
    return result.contains(k) && result[k].is_number() ? FixedText(result[k].get<double>(), digits) : std::string("–");
  };
  json lines = json::array();
  lines.push_back("kinematic rollout · " + result.value("status", std::string("?")) + " · " + result.value("solver", std::string("")));
  if (result.contains("cost") && result.contains("initial_cost"))
    lines.push_back("cost " + FixedText(result["initial_cost"].value("total", NAN), 3) + " → " +
                    FixedText(result["cost"].value("total", NAN), 3));
  lines.push_back("clearance " + number("initial_min_clearance", 3) + " → " + number("min_clearance", 3) +
                  " m (required " + FixedText(request.clearance, 3) + ")");
  out["summary"] = json{{"lines", lines}};

  // The task path: L1's position in L2's frame, optimised and initial, in the μ ± 2σ tube.
  std::vector<int> samples = DecimateTimes(t, options.max_task_samples, std::numeric_limits<double>::infinity());
  if (result.contains("task_trajectory")) {
    const json& task = result.at("task_trajectory");
    const std::string w = Where(source, "\"task_trajectory\"");
    const std::vector<std::string> components = Strings(Field(task, "components", w), w + ": \"components\"");
    const int d = static_cast<int>(components.size());
    if (d >= 3) {
      const Eigen::MatrixXd x = Rows(Field(task, "x", w), n, d, w + ": \"x\"");
      const Eigen::MatrixXd x0 = Rows(Field(task, "initial_x", w), n, d, w + ": \"initial_x\"");
      const Eigen::MatrixXd mean = Rows(Field(task, "mean", w), n, d, w + ": \"mean\"");
      const Eigen::MatrixXd sd = Rows(Field(task, "std", w), n, d, w + ": \"std\"");
      json task_t = json::array();
      for (int s : samples) task_t.push_back(Round(t[s], 4));
      json via{{"t", json::array()}, {"optimised", json::array()}, {"initial", json::array()}};
      if (result.contains("viapoints")) {
        const json& vp = result.at("viapoints");
        const std::string wv = Where(source, "\"viapoints\"");
        const std::vector<double> vt = Numbers(Field(vp, "times", wv), wv + ": \"times\"");
        const Eigen::MatrixXd values = Rows(Field(vp, "values", wv), static_cast<int>(vt.size()), d, wv + ": \"values\"");
        std::vector<int> all(vt.size()), at_mean;
        for (std::size_t k = 0; k < vt.size(); ++k) {
          all[k] = static_cast<int>(k);
          // The initial via-points are the primitive mean at the via-point times.
          const auto it = std::lower_bound(t.begin(), t.end(), t.front() + vt[k] - 1e-9);
          at_mean.push_back(std::min<int>(n - 1, static_cast<int>(it - t.begin())));
          via["t"].push_back(Round(vt[k], 4));
        }
        via["optimised"] = Rows3(values, all);
        via["initial"] = Rows3(mean, at_mean);
      }
      // x is expressed in L2's task frame F, which may be L2's body frame turned by a constant
      // rotation (a heading fixed at the start, solver/movement/task_frames.h). Recover R_2F from
      // the rollout: y = L1 in L2's body axes = R_2F x at every sample (orthogonal Procrustes).
      Mat3 R_2F = Mat3::Identity();
      {
        Mat3 H = Mat3::Zero();
        std::vector<Vec3> ys(n);
        for (int i = 0; i < n; ++i) {
          ForwardKinematics(model, data, Q.row(i).transpose());
          const Iso3 X_W2 = l2 > 0 ? data.X_WB[l2] : Iso3::Identity();
          ys[i] = X_W2.linear().transpose() * (data.X_WB[l1].translation() - X_W2.translation());
          H += ys[i] * x.row(i).head<3>();
        }
        Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
        Mat3 D = Mat3::Identity();
        D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
        R_2F = svd.matrixU() * D * svd.matrixV().transpose();
        double worst = 0;
        for (int i = 0; i < n; ++i) worst = std::max(worst, (ys[i] - R_2F * x.row(i).head<3>().transpose()).norm());
        if (worst > 2e-3)
          warnings.push_back("the task path does not match L1's motion in any turned frame of L2 (worst " +
                             std::to_string(worst) + " m); it may be drawn in the wrong place");
      }
      Eigen::Quaterniond q_2F(R_2F);
      if (q_2F.w() < 0) q_2F.coeffs() = -q_2F.coeffs();
      out["task"] = json{{"frame", scene.l2_entry},
                         {"rotation", {Round(q_2F.w(), 6), Round(q_2F.x(), 6), Round(q_2F.y(), 6), Round(q_2F.z(), 6)}},
                         {"label", "optimised path (L1 in L2)"},
                         {"initial_label", "initial path (primitive-mean via-points)"},
                         {"components", components},
                         {"t", task_t},
                         {"x", Rows3(x, samples)},
                         {"initial_x", Rows3(x0, samples)},
                         {"mean", Rows3(mean, samples)},
                         {"std", Rows3(sd, samples, 5)},
                         {"via", via}};
    }
  }

  if (result.contains("clearance_trajectory") && result["clearance_trajectory"].is_object()) {
    const json& c = result.at("clearance_trajectory");
    const std::string w = Where(source, "\"clearance_trajectory\"");
    const std::vector<double> opt = Numbers(Field(c, "optimised", w), w + ": \"optimised\"", true);
    const std::vector<double> ini = Numbers(Field(c, "initial", w), w + ": \"initial\"", true);
    if (static_cast<int>(opt.size()) != n || static_cast<int>(ini.size()) != n)
      throw InputError(w + ": expected " + std::to_string(n) + " values per trajectory, got " + std::to_string(opt.size()) +
                       " and " + std::to_string(ini.size()));
    json ct = json::array();
    for (int s : samples) ct.push_back(Round(t[s], 4));
    out["clearance"] = json{{"t", ct},
                            {"values", Pick(opt, samples, 5)},
                            {"initial", Pick(ini, samples, 5)},
                            {"label", "kinematic rollout: optimised (solid), initial (dashed); required (red)"},
                            {"required", request.clearance}};
  }

  out["camera"] = OpeningCamera(model, request, scene, X);
  out["decimation"] = json{{"input_frames", n}, {"frames", frames.size()}, {"task_samples", samples.size()}};
  out["warnings"] = warnings;
  return out;
}

namespace {
std::string ShippedRequestPath(const std::string& name, const std::string& source) {
  const fs::path shipped = fs::path(ShippedRequestDirectory()) / (name + ".json");
  if (name.empty() || name.find('/') != std::string::npos || !fs::exists(shipped))
    throw InputError(source + ": it names request '" + name +
                     "', which is not a shipped request (service/requests/); give --request REQUEST.json");
  return shipped.string();
}
}  // namespace

json BuildViewData(const std::string& input, const ViewOptions& options) {
  std::string path = input;
  if (fs::is_directory(input)) {
    // An experiment's folder: its execution record if it has one, else its solve result.
    std::vector<std::string> records, results, other;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(input))
      if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      json j;
      bool ok = true;
      try {
        j = LoadJsonFile(f.string(), "input file");
      } catch (const InputError&) {
        ok = false;  // not one of ours: listed below if nothing else is found
      }
      if (ok && IsRecord(j)) records.push_back(f.string());
      else if (ok && IsSolveResult(j) && j.contains("trajectory")) results.push_back(f.string());
      else other.push_back(f.filename().string());
    }
    if (records.size() == 1) {
      path = records.front();
    } else if (records.empty() && results.size() == 1) {
      path = results.front();
    } else {
      throw InputError("folder '" + input + "': expected one execution record (motif execute --record) or one motif solve "
                       "result (*.json), found " + std::to_string(records.size()) + " records" +
                       (records.empty() ? "" : " (" + Join(records) + ")") + " and " + std::to_string(results.size()) +
                       " results" + (results.empty() ? "" : " (" + Join(results) + ")") +
                       (other.empty() ? "" : "; other files: " + Join(other)) + "; name the one to view");
    }
  } else if (!fs::exists(input)) {
    throw InputError("cannot open '" + input + "': no such file or folder");
  }
  const json j = ReadJsonFile(path);
  if (IsRecord(j)) {
    const MovementRequest request =
        LoadRequest(options.request.empty() ? ShippedRequestPath(j.value("name", ""), path) : options.request);
    return ViewDataFromRecord(j, path, request, options);
  }
  if (!IsSolveResult(j))
    throw InputError(path + ": expected a motif solve result (an object with \"name\", \"status\", \"trajectory\", "
                            "\"task_trajectory\") or an execution record (\"format\": \"motif-execution-record\"), got " +
                     (j.is_object() ? "an object without them" : std::string(j.type_name())));
  if (!j.contains("trajectory"))
    throw InputError(path + ": the result has no trajectory (status \"" + j.value("status", std::string("?")) +
                     "\": " + j.value("message", std::string("")) + ")");
  const MovementRequest request =
      LoadRequest(options.request.empty() ? ShippedRequestPath(j.value("name", ""), path) : options.request);
  return ViewDataFromResult(j, path, request, options);
}

}  // namespace motif::viewer
