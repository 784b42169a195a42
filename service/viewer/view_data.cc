#include "service/viewer/view_data.h"

#include "model/error.h"
#include "model/kinematics.h"
#include "service/viewer/stl.h"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

namespace motif::viewer {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

// Rounded to a multiple of 10^-digits, so the JSON text stays short (nlohmann writes the
// shortest round-trip form of a double).
double Round(double v, int digits) {
  const double s = std::pow(10.0, digits);
  const double r = std::round(v * s) / s;
  return r == 0.0 ? 0.0 : r;
}

void AppendPose(const Iso3& X, json& out) {
  Eigen::Quaterniond q(X.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Vec3 p = X.translation();
  for (double v : {p.x(), p.y(), p.z()}) out.push_back(Round(v, 4));
  for (double v : {q.w(), q.x(), q.y(), q.z()}) out.push_back(Round(v, 5));
}

json PoseJson(const Iso3& X) {
  json out = json::array();
  AppendPose(X, out);
  return out;
}

std::string Where(const std::string& source, const std::string& field) { return source + ": " + field; }

const json& Field(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw InputError(where + ": expected a field \"" + key + "\"");
  return j.at(key);
}

std::vector<double> Numbers(const json& j, const std::string& where, bool allow_null = false) {
  if (!j.is_array()) throw InputError(where + ": expected an array of numbers");
  std::vector<double> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    if (allow_null && j[i].is_null()) {
      out.push_back(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    if (!j[i].is_number() || !std::isfinite(j[i].get<double>()))
      throw InputError(where + "[" + std::to_string(i) + "]: expected a finite number, got " + j[i].dump());
    out.push_back(j[i].get<double>());
  }
  return out;
}

// An array of `rows` arrays of `cols` finite numbers (cols < 0: any, but all alike).
Eigen::MatrixXd Rows(const json& j, int rows, int cols, const std::string& where) {
  if (!j.is_array()) throw InputError(where + ": expected an array of arrays");
  if (rows >= 0 && static_cast<int>(j.size()) != rows)
    throw InputError(where + ": expected " + std::to_string(rows) + " rows, got " + std::to_string(j.size()));
  const int n = static_cast<int>(j.size());
  if (cols < 0) cols = n ? static_cast<int>(j[0].is_array() ? j[0].size() : 0) : 0;
  Eigen::MatrixXd m(n, cols);
  for (int r = 0; r < n; ++r) {
    const std::string w = where + "[" + std::to_string(r) + "]";
    const std::vector<double> v = Numbers(j[r], w);
    if (static_cast<int>(v.size()) != cols)
      throw InputError(w + ": expected " + std::to_string(cols) + " numbers, got " + std::to_string(v.size()));
    for (int c = 0; c < cols; ++c) m(r, c) = v[c];
  }
  return m;
}

std::vector<std::string> Strings(const json& j, const std::string& where) {
  if (!j.is_array()) throw InputError(where + ": expected an array of names");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_string()) throw InputError(where + "[" + std::to_string(i) + "]: expected a name, got " + j[i].dump());
    out.push_back(j[i].get<std::string>());
  }
  return out;
}

std::string Join(const std::vector<std::string>& v, std::size_t limit = 8) {
  std::string s;
  for (std::size_t i = 0; i < v.size() && i < limit; ++i) s += (i ? ", " : "") + v[i];
  if (v.size() > limit) s += ", …";
  return s;
}

const char* ShapeType(Geometry::Kind kind) {
  switch (kind) {
    case Geometry::Kind::kBox: return "box";
    case Geometry::Kind::kSphere: return "sphere";
    case Geometry::Kind::kCylinder: return "cylinder";
    case Geometry::Kind::kCapsule: return "capsule";
    case Geometry::Kind::kMesh: return "mesh";
  }
  return "box";
}

using Rgba = std::array<double, 4>;

// Colour of a scene object: a colour word in its name ("cup_red") wins, else its role.
Rgba ObjectColor(const std::string& name, const std::string& role) {
  static const std::vector<std::pair<std::string, Rgba>> words{
      {"red", {0.86, 0.18, 0.16, 1}},   {"blue", {0.16, 0.36, 0.85, 1}},  {"green", {0.18, 0.66, 0.28, 1}},
      {"yellow", {0.95, 0.8, 0.15, 1}}, {"orange", {0.95, 0.5, 0.1, 1}},  {"purple", {0.55, 0.3, 0.75, 1}},
      {"white", {0.93, 0.93, 0.93, 1}}, {"black", {0.12, 0.12, 0.12, 1}}, {"grey", {0.55, 0.55, 0.55, 1}}};
  for (const auto& [word, c] : words)
    if (name.find(word) != std::string::npos) return c;
  if (role == "table") return {0.7, 0.55, 0.38, 1};
  if (role == "obstacle") return {0.45, 0.42, 0.4, 1};
  return {0.3, 0.55, 0.8, 1};
}

// Geometry as the page draws it; mesh files are read once and shared by index.
class ShapeWriter {
 public:
  json Shape(const Geometry& g, const Rgba& color, std::vector<std::string>& warnings) {
    json s{{"type", ShapeType(g.kind)}, {"pose", PoseJson(g.X_BG)}};
    json size = json::array();
    for (int i = 0; i < 3; ++i) size.push_back(Round(g.size[i], 5));
    s["size"] = size;
    s["color"] = json::array({Round(color[0], 3), Round(color[1], 3), Round(color[2], 3), Round(color[3], 3)});
    if (g.kind == Geometry::Kind::kMesh) {
      const int index = Mesh(g.mesh, warnings);
      if (index < 0) return nullptr;
      s["mesh"] = index;
    }
    return s;
  }
  json meshes() const { return meshes_; }

 private:
  int Mesh(const std::string& path, std::vector<std::string>& warnings) {
    auto it = index_.find(path);
    if (it != index_.end()) return it->second;
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    int index = -1;
    if (ext != ".stl") {
      warnings.push_back("mesh '" + path + "': only STL meshes are drawn; left out");
    } else {
      const TriangleMesh mesh = LoadStl(path);
      json positions = json::array();
      // Mesh units are usually metres or millimetres: keep 5 significant digits of the extent.
      float extent = 0;
      for (float v : mesh.positions) extent = std::max(extent, std::abs(v));
      const int digits = std::max(0, 5 - static_cast<int>(std::ceil(std::log10(std::max(extent, 1e-6f)))));
      for (float v : mesh.positions) positions.push_back(Round(v, digits));
      index = static_cast<int>(meshes_.size());
      meshes_.push_back(json{{"source", path}, {"positions", std::move(positions)}});
    }
    index_[path] = index;
    return index;
  }

  std::map<std::string, int> index_;
  json meshes_ = json::array();
};

// Visual geometry of every URDF link (the Model keeps collision geometry only).
struct LinkVisual {
  Geometry geometry;
  Rgba color{0.7, 0.7, 0.72, 1};
};

std::string ResolveMeshPath(const std::string& filename, const std::string& urdf_dir) {
  const std::string pkg = "package://", file = "file://";
  if (filename.rfind(pkg, 0) == 0) {
    const std::string rest = filename.substr(pkg.size());
    const auto slash = rest.find('/');
    return (fs::path(urdf_dir) / (slash == std::string::npos ? rest : rest.substr(slash + 1))).string();
  }
  if (filename.rfind(file, 0) == 0) return filename.substr(file.size());
  if (fs::path(filename).is_relative()) return (fs::path(urdf_dir) / filename).string();
  return filename;
}

std::map<std::string, std::vector<LinkVisual>> UrdfVisuals(const std::string& urdf_path) {
  std::map<std::string, std::vector<LinkVisual>> out;
  urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(urdf_path);
  if (!urdf) throw InputError("cannot read the visual geometry of URDF '" + urdf_path + "'");
  const std::string dir = fs::absolute(urdf_path).parent_path().string();
  for (const auto& [name, link] : urdf->links_) {
    if (!link) continue;
    for (const auto& v : link->visual_array) {
      if (!v || !v->geometry) continue;
      LinkVisual lv;
      Geometry& g = lv.geometry;
      const urdf::Pose& o = v->origin;
      double qx, qy, qz, qw;
      o.rotation.getQuaternion(qx, qy, qz, qw);
      g.X_BG.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
      g.X_BG.translation() = Vec3(o.position.x, o.position.y, o.position.z);
      switch (v->geometry->type) {
        case urdf::Geometry::BOX: {
          auto* b = static_cast<const urdf::Box*>(v->geometry.get());
          g.kind = Geometry::Kind::kBox;
          g.size = Vec3(b->dim.x, b->dim.y, b->dim.z);
          break;
        }
        case urdf::Geometry::SPHERE:
          g.kind = Geometry::Kind::kSphere;
          g.size = Vec3(static_cast<const urdf::Sphere*>(v->geometry.get())->radius, 0, 0);
          break;
        case urdf::Geometry::CYLINDER: {
          auto* c = static_cast<const urdf::Cylinder*>(v->geometry.get());
          g.kind = Geometry::Kind::kCylinder;
          g.size = Vec3(c->radius, c->length, 0);
          break;
        }
        case urdf::Geometry::MESH: {
          auto* m = static_cast<const urdf::Mesh*>(v->geometry.get());
          g.kind = Geometry::Kind::kMesh;
          g.mesh = ResolveMeshPath(m->filename, dir);
          g.size = Vec3(m->scale.x, m->scale.y, m->scale.z);
          break;
        }
        default: continue;
      }
      urdf::MaterialSharedPtr material = v->material;
      if (!material && !v->material_name.empty()) material = urdf->getMaterial(v->material_name);
      if (material) lv.color = {material->color.r, material->color.g, material->color.b, material->color.a};
      out[name].push_back(lv);
    }
  }
  return out;
}

// True if `body` hangs (through any chain) from a robot body: an object carried by a hand.
bool Carried(const Model& model, int body) {
  for (int b = model.body(body).parent; b > 0; b = model.body(b).parent)
    if (!model.body(b).is_object) return true;
  return false;
}

json Rows3(const Eigen::MatrixXd& m, const std::vector<int>& rows, int digits = 4) {
  json out = json::array();
  for (int r : rows) out.push_back(json::array({Round(m(r, 0), digits), Round(m(r, 1), digits), Round(m(r, 2), digits)}));
  return out;
}

json Pick(const std::vector<double>& v, const std::vector<int>& rows, int digits) {
  json out = json::array();
  for (int r : rows) out.push_back(std::isfinite(v[r]) ? json(Round(v[r], digits)) : json(nullptr));
  return out;
}

std::string ShippedRequestDirectory() { return MOTIF_REQUEST_DIR; }

bool IsSolveResult(const json& j) { return j.is_object() && j.contains("status") && j.contains("name") && (j.contains("trajectory") || j.contains("message")); }

json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open '" + path + "'");
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    throw InputError(path + ": malformed JSON: " + e.what());
  }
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
  const std::vector<double> t = Numbers(Field(traj, "t", Where(source, "\"trajectory\"")), Where(source, "\"trajectory\": \"t\""));
  if (t.size() < 2) throw InputError(Where(source, "\"trajectory\": \"t\"") + ": expected at least 2 times, got " + std::to_string(t.size()));
  for (std::size_t i = 1; i < t.size(); ++i)
    if (t[i] < t[i - 1])
      throw InputError(Where(source, "\"trajectory\": \"t\"") + "[" + std::to_string(i) + "]: expected non-decreasing times");
  const std::vector<std::string> joints = Strings(Field(traj, "joints", Where(source, "\"trajectory\"")),
                                                  Where(source, "\"trajectory\": \"joints\""));
  const int n = static_cast<int>(t.size());
  const Eigen::MatrixXd Q = Rows(Field(traj, "q", Where(source, "\"trajectory\"")), n, static_cast<int>(joints.size()),
                                 Where(source, "\"trajectory\": \"q\""));

  auto session = BuildSession(request);
  Model& model = *session->model;
  std::vector<std::string> model_joints;
  for (int i = 0; i < model.nq(); ++i) model_joints.push_back(model.coordinate(i).name);
  if (joints != model_joints)
    throw InputError(Where(source, "\"trajectory\": \"joints\"") + ": expected the " + std::to_string(model_joints.size()) +
                     " joints of request '" + request.source + "' (" + Join(model_joints) + "), got " +
                     std::to_string(joints.size()) + " (" + Join(joints) + ")");

  std::vector<std::string> warnings;
  const double start_gap = (Q.row(0).transpose() - session->q_start).cwiseAbs().maxCoeff();
  if (start_gap > 1e-3)
    warnings.push_back("the result starts " + std::to_string(start_gap) + " rad away from the start of request '" +
                       request.source + "': was it solved from another request?");

  const int l1 = session->links->body(0), l2 = session->links->body(1);
  std::map<std::string, std::string> roles;
  for (const SceneObject& o : request.scene.objects) roles[o.name] = o.role;
  const auto visuals = UrdfVisuals(request.robot);

  // Bodies with something to draw (and L2, whose frame carries the task path).
  ShapeWriter shapes;
  json bodies = json::array();
  std::vector<int> drawn;
  int l2_index = -1;
  for (int b = 1; b < model.num_bodies(); ++b) {
    const Body& body = model.body(b);
    json visual = json::array(), collision = json::array();
    const std::string role = body.is_object ? (roles.count(body.name) ? roles[body.name] : "object") : "robot";
    if (body.is_object) {
      for (const Geometry& g : body.collisions) {
        visual.push_back(shapes.Shape(g, ObjectColor(body.name, role), warnings));
        collision.push_back(shapes.Shape(g, {1.0, 0.55, 0.0, 0.45}, warnings));
      }
    } else {
      auto it = visuals.find(body.name);
      if (it != visuals.end())
        for (const LinkVisual& v : it->second) {
          json s = shapes.Shape(v.geometry, v.color, warnings);
          if (!s.is_null()) visual.push_back(s);
        }
      for (const Geometry& g : body.collisions) {
        json s = shapes.Shape(g, {1.0, 0.55, 0.0, 0.45}, warnings);
        if (!s.is_null()) collision.push_back(s);
      }
    }
    if (visual.empty() && collision.empty() && b != l2) continue;
    if (b == l2) l2_index = static_cast<int>(bodies.size());
    bodies.push_back(json{{"name", body.name},
                          {"role", role},
                          {"slot", b == l1 ? "L1" : b == l2 ? "L2" : ""},
                          {"carried", body.is_object && Carried(model, b)},
                          {"visual", visual},
                          {"collision", collision}});
    drawn.push_back(b);
  }

  // Poses over the kept frames; a body that never moves gets one pose.
  const std::vector<int> frames = DecimateTimes(t, options.max_frames, options.max_rate);
  Data data(model);
  std::vector<std::vector<Iso3>> X(drawn.size());
  Eigen::AlignedBox3d box;
  for (int f : frames) {
    ForwardKinematics(model, data, Q.row(f).transpose());
    for (std::size_t i = 0; i < drawn.size(); ++i) {
      X[i].push_back(data.X_WB[drawn[i]]);
      // The opening view frames the robot at the start and the objects over time, the table
      // only by its top (its legs and the floor are not what one looks at).
      const Body& body = model.body(drawn[i]);
      if (body.is_object && roles[body.name] == "table") {
        if (f == frames.front() && !body.collisions.empty())
          box.extend((data.X_WB[drawn[i]] * body.collisions.front().X_BG).translation());
        continue;
      }
      for (const Geometry& g : body.collisions)
        if (body.is_object || f == frames.front()) box.extend((data.X_WB[drawn[i]] * g.X_BG).translation());
    }
  }
  json tracks = json::array();
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    bool moves = false;
    for (const Iso3& Xi : X[i]) moves |= !Xi.isApprox(X[i].front(), 1e-9);
    json track = json::array();
    if (!moves) AppendPose(X[i].front(), track);
    else
      for (const Iso3& Xi : X[i]) AppendPose(Xi, track);
    bodies[i]["track"] = static_cast<int>(i);
    tracks.push_back(std::move(track));
  }
  json frame_t = json::array();
  for (int f : frames) frame_t.push_back(Round(t[f], 4));

  json out{{"format", "motif-view 1"},
           {"name", result.value("name", request.name)},
           {"kind", "solve"},
           {"source", source},
           {"bodies", bodies},
           {"meshes", shapes.meshes()},
           {"frames", {{"t", frame_t}, {"poses", tracks}}}};

  json summary{{"status", result.value("status", "")}, {"solver", result.value("solver", "")}};
  for (const char* k : {"cost", "initial_cost"})
    if (result.contains(k) && result[k].is_object() && result[k].contains("total")) summary[k] = result[k]["total"];
  for (const char* k : {"min_clearance", "initial_min_clearance", "clearance"})
    if (result.contains(k)) summary[k] = result[k];
  out["summary"] = summary;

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
      out["task"] = json{{"frame", l2_index},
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
                            {"optimised", Pick(opt, samples, 5)},
                            {"initial", Pick(ini, samples, 5)},
                            {"required", request.clearance}};
  }

  // Opening view: from the front left, above, looking at the middle of the scene.
  const Vec3 centre = box.isEmpty() ? Vec3(0.3, 0, 0.8) : Vec3(box.center());
  const double radius = box.isEmpty() ? 1.0 : std::max(0.4, 0.5 * box.diagonal().norm() + 0.05);
  const double fov = 40.0;
  const Vec3 dir = Vec3(0.95, 0.85, 0.6).normalized();
  const Vec3 eye = centre + dir * (0.95 * radius / std::sin(fov * M_PI / 360.0));
  out["camera"] = json{{"position", {Round(eye.x(), 4), Round(eye.y(), 4), Round(eye.z(), 4)}},
                       {"target", {Round(centre.x(), 4), Round(centre.y(), 4), Round(centre.z(), 4)}},
                       {"fov", fov}};
  out["decimation"] = json{{"input_frames", n}, {"frames", frames.size()}, {"task_samples", samples.size()}};
  out["warnings"] = warnings;
  return out;
}

json BuildViewData(const std::string& input, const ViewOptions& options) {
  std::string path = input;
  if (fs::is_directory(input)) {
    std::vector<std::string> found, other;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(input))
      if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      std::ifstream in(f);
      const json j = json::parse(in, nullptr, false);
      if (!j.is_discarded() && IsSolveResult(j) && j.contains("trajectory")) found.push_back(f.string());
      else other.push_back(f.filename().string());
    }
    if (found.size() != 1)
      throw InputError("folder '" + input + "': expected exactly one motif solve result (*.json with a \"trajectory\"), found " +
                       std::to_string(found.size()) + (found.empty() ? "" : " (" + Join(found) + ")") +
                       (other.empty() ? "" : "; other files: " + Join(other)) + "; name the one to view");
    path = found.front();
  } else if (!fs::exists(input)) {
    throw InputError("cannot open '" + input + "': no such file or folder");
  }
  const json j = ReadJsonFile(path);
  if (!IsSolveResult(j))
    throw InputError(path + ": expected a motif solve result (an object with \"name\", \"status\", \"trajectory\", "
                            "\"task_trajectory\"), got " + (j.is_object() ? "an object without them" : std::string(j.type_name())));
  if (!j.contains("trajectory"))
    throw InputError(path + ": the result has no trajectory (status \"" + j.value("status", std::string("?")) +
                     "\": " + j.value("message", std::string("")) + ")");
  std::string request_path = options.request;
  if (request_path.empty()) {
    const std::string name = j.value("name", "");
    const fs::path shipped = fs::path(ShippedRequestDirectory()) / (name + ".json");
    if (name.empty() || name.find('/') != std::string::npos || !fs::exists(shipped))
      throw InputError(path + ": the result names request '" + name +
                       "', which is not a shipped request (service/requests/); give --request REQUEST.json");
    request_path = shipped.string();
  }
  const MovementRequest request = LoadRequest(request_path);
  return ViewDataFromResult(j, path, request, options);
}

}  // namespace motif::viewer
