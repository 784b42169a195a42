// Page data of an execution record (motif execute --record; format in service/execute.h).
#include "model/error.h"
#include "model/kinematics.h"
#include "model/linked_objects.h"
#include "model/scene.h"
#include "service/viewer/view_data.h"
#include "service/viewer/view_parts.h"
#include "solver/movement/movement.h"

#include <cmath>
#include <limits>
#include <set>

namespace motif::viewer {

using namespace parts;

json ViewDataFromRecord(const json& record, const std::string& source, const MovementRequest& request,
                        const ViewOptions& options) {
  if (record.value("version", 0) != 1)
    throw InputError(Where(source, "\"version\"") + ": expected 1, got " + (record.contains("version") ? record["version"].dump() : "none"));
  const std::vector<std::string> joints = Strings(Field(record, "joints", source), Where(source, "\"joints\""));
  const std::vector<std::string> objects = Strings(Field(record, "objects", source), Where(source, "\"objects\""));
  const json& frames_in = Field(record, "frames", source);
  if (!frames_in.is_array() || frames_in.size() < 2)
    throw InputError(Where(source, "\"frames\"") + ": expected at least 2 frames");

  Model model = LoadUrdf(RobotUrdfPath(request));
  AddScene(model, request.scene);
  CheckJoints(model, joints, Where(source, "\"joints\""), request.source);
  std::vector<int> object_body;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const int b = model.FindBody(objects[k]);
    if (b < 0 || !model.body(b).is_object)
      throw InputError(Where(source, "\"objects\"") + "[" + std::to_string(k) + "]: '" + objects[k] +
                       "' is not an object of the scene of request '" + request.source + "'");
    object_body.push_back(b);
  }
  // L1 and L2 as the movement binds them: the attention list over the scene's saliencies.
  LinkedObjects links(2, 0.1, 0.05);
  links.Update(model);
  const int l1 = links.body(0), l2 = links.body(1);

  std::set<std::string> grasped;
  if (record.contains("events") && record["events"].is_array())
    for (const json& e : record["events"])
      if (e.is_object() && e.value("type", std::string()) == "grasp") grasped.insert(e.value("object", std::string()));
  DrawnScene scene = DrawScene(model, request, l1, l2, [&](int b) { return grasped.count(model.body(b).name) > 0; });

  // Every frame: measured joints and object poses, validated.
  const int n = static_cast<int>(frames_in.size());
  std::vector<double> t(n), clearance(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<Eigen::VectorXd> Q(n);
  std::vector<std::vector<Iso3>> poses(n);
  bool have_clearance = false;
  for (int f = 0; f < n; ++f) {
    const std::string w = Where(source, "\"frames\"[" + std::to_string(f) + "]");
    const json& fr = frames_in[f];
    const std::vector<double> tf = Numbers(json::array({Field(fr, "t", w)}), w + ": \"t\"");
    t[f] = tf[0];
    if (f > 0 && t[f] < t[f - 1]) throw InputError(w + ": \"t\": expected non-decreasing times");
    const std::vector<double> q = Numbers(Field(fr, "q", w), w + ": \"q\"");
    if (static_cast<int>(q.size()) != model.nq())
      throw InputError(w + ": \"q\": expected " + std::to_string(model.nq()) + " numbers, got " + std::to_string(q.size()));
    Q[f] = Eigen::Map<const Eigen::VectorXd>(q.data(), model.nq());
    const json& op = Field(fr, "objects", w);
    if (!op.is_array() || op.size() != objects.size())
      throw InputError(w + ": \"objects\": expected " + std::to_string(objects.size()) + " poses");
    for (std::size_t k = 0; k < objects.size(); ++k)
      poses[f].push_back(PoseFrom(op[k], w + ": \"objects\"[" + std::to_string(k) + "] (" + objects[k] + ")"));
    if (fr.contains("clearance") && !fr["clearance"].is_null()) {
      clearance[f] = Numbers(json::array({fr["clearance"]}), w + ": \"clearance\"")[0];
      have_clearance = true;
    }
  }

  // Poses over the kept frames: the robot by forward kinematics of the measured joints, the
  // objects as measured (a carried object therefore moves with the hand as physics moved it).
  std::vector<int> entry_of_object(objects.size(), -1);
  for (std::size_t k = 0; k < objects.size(); ++k)
    for (std::size_t i = 0; i < scene.body.size(); ++i)
      if (scene.body[i] == object_body[k]) entry_of_object[k] = static_cast<int>(i);
  const std::vector<int> frames = DecimateTimes(t, options.max_frames, options.max_rate);
  Data data(model);
  std::vector<std::vector<Iso3>> X(scene.body.size());
  for (int f : frames) {
    ForwardKinematics(model, data, Q[f]);
    std::vector<Iso3> Xf(scene.body.size());
    for (std::size_t i = 0; i < scene.body.size(); ++i) Xf[i] = data.X_WB[scene.body[i]];
    for (std::size_t k = 0; k < objects.size(); ++k)
      if (entry_of_object[k] >= 0) Xf[entry_of_object[k]] = poses[f][k];
    for (std::size_t i = 0; i < scene.body.size(); ++i) X[i].push_back(Xf[i]);
  }
  json bodies = scene.bodies;
  const json tracks = Tracks(X, bodies);
  json frame_t = json::array();
  for (int f : frames) frame_t.push_back(Round(t[f], 4));

  json out{{"format", "motif-view 1"},
           {"name", record.value("name", request.name)},
           {"kind", "record"},
           {"source", source},
           {"bodies", bodies},
           {"meshes", scene.meshes},
           {"frames", {{"t", frame_t}, {"poses", tracks}}}};

  const json outcome = record.contains("outcome") && record["outcome"].is_object() ? record["outcome"] : json::object();
  auto number = [&](const char* k, double scale, int digits) {
    return outcome.contains(k) && outcome[k].is_number() ? FixedText(scale * outcome[k].get<double>(), digits) : std::string("–");
  };
  json lines = json::array();
  lines.push_back("physics (Bullet) · " + outcome.value("status", std::string("no outcome")));
  lines.push_back("placement " + number("placement_error_m", 1000, 1) + " mm, tilt " + number("tilt_deg", 1, 1) + "°");
  lines.push_back("clearance " + number("min_clearance_m", 1, 3) + " m (required " + FixedText(request.clearance, 3) + ")");
  if (outcome.contains("unplanned_contacts") && outcome["unplanned_contacts"].is_array() && !outcome["unplanned_contacts"].empty())
    lines.push_back(std::to_string(outcome["unplanned_contacts"].size()) + " unplanned contact(s)");
  out["summary"] = json{{"lines", lines}};

  // L1's executed path in L2's frame, in the primitive's tube.
  const std::vector<int> samples = DecimateTimes(t, options.max_task_samples, std::numeric_limits<double>::infinity());
  int k1 = -1, k2 = -1;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    if (object_body[k] == l1) k1 = static_cast<int>(k);
    if (object_body[k] == l2) k2 = static_cast<int>(k);
  }
  const learning::Primitive& p = request.primitive;
  if (k1 >= 0 && (k2 >= 0 || l2 == 0) && p.dim() >= 3) {
    // L2's task frame F: L2's body frame turned about its z axis by the heading the movement
    // fixes at its start (solver/movement/task_frames.h; 0 for a full frame).
    const double heading = BuildSession(request)->movement->heading();
    const Mat3 R_2F = Eigen::AngleAxisd(heading, Vec3::UnitZ()).toRotationMatrix();
    Eigen::MatrixXd x(n, 3);
    for (int f = 0; f < n; ++f) {
      const Iso3 X_WL2 = k2 >= 0 ? poses[f][k2] : Iso3::Identity();
      x.row(f) = (R_2F.transpose() * (X_WL2.inverse() * poses[f][k1].translation())).transpose();
    }
    const Eigen::MatrixXd sd = p.StandardDeviation();
    std::vector<int> all(p.steps());
    for (int i = 0; i < p.steps(); ++i) all[i] = i;
    json task_t = json::array();
    for (int s : samples) task_t.push_back(Round(t[s], 4));
    out["task"] = json{{"frame", scene.l2_entry},
                       {"rotation", {Round(std::cos(heading / 2), 6), 0.0, 0.0, Round(std::sin(heading / 2), 6)}},
                       {"label", "executed path (L1 in L2, measured)"},
                       {"t", task_t},
                       {"x", Rows3(x, samples)},
                       {"mean", Rows3(p.mean, all)},
                       {"std", Rows3(sd, all, 5)},
                       {"via", {{"t", json::array()}, {"optimised", json::array()}, {"initial", json::array()}}}};
  }
  if (have_clearance) {
    json ct = json::array();
    for (int s : samples) ct.push_back(Round(t[s], 4));
    out["clearance"] = json{{"t", ct}, {"values", Pick(clearance, samples, 5)}, {"label", "measured in Bullet; required (red)"},
                            {"required", request.clearance}};
  }
  json nodes = json::array();
  if (record.contains("phases") && record["phases"].is_array())
    for (const json& ph : record["phases"])
      if (ph.is_object() && ph.contains("start") && ph.contains("end") && ph["start"].is_number() && ph["end"].is_number())
        nodes.push_back(json{{"name", ph.value("name", std::string())}, {"t0", ph["start"]}, {"t1", ph["end"]}});
  if (!nodes.empty()) out["nodes"] = nodes;

  out["camera"] = OpeningCamera(model, request, scene, X);
  out["decimation"] = json{{"input_frames", n}, {"frames", frames.size()}, {"task_samples", samples.size()}};
  out["warnings"] = scene.warnings;
  return out;
}

}  // namespace motif::viewer
