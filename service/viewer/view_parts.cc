#include "service/viewer/view_parts.h"

#include "model/error.h"
#include "model/json_input.h"
#include "service/viewer/stl.h"
#include "solver/movement/robot_description.h"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

namespace motif::viewer::parts {

namespace fs = std::filesystem;

namespace {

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

}  // namespace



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

std::vector<double> Numbers(const json& j, const std::string& where, bool allow_null) {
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

std::string Join(const std::vector<std::string>& v, std::size_t limit) {
  std::string s;
  for (std::size_t i = 0; i < v.size() && i < limit; ++i) s += (i ? ", " : "") + v[i];
  if (v.size() > limit) s += ", …";
  return s;
}

json Rows3(const Eigen::MatrixXd& m, const std::vector<int>& rows, int digits) {
  json out = json::array();
  for (int r : rows) out.push_back(json::array({Round(m(r, 0), digits), Round(m(r, 1), digits), Round(m(r, 2), digits)}));
  return out;
}

json Pick(const std::vector<double>& v, const std::vector<int>& rows, int digits) {
  json out = json::array();
  for (int r : rows) out.push_back(std::isfinite(v[r]) ? json(Round(v[r], digits)) : json(nullptr));
  return out;
}

// Regular files only, size-capped, depth and number limits (model/json_input.h).
json ReadJsonFile(const std::string& path) { return LoadJsonFile(path, "input file"); }

std::string FixedText(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

Iso3 PoseFrom(const json& j, const std::string& where) {
  const std::vector<double> v = Numbers(j, where);
  if (v.size() != 7) throw InputError(where + ": expected a pose [x, y, z, qw, qx, qy, qz], got " + std::to_string(v.size()) + " numbers");
  const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
  if (std::abs(q.norm() - 1.0) > 1e-3) throw InputError(where + ": expected a unit quaternion, its norm is " + std::to_string(q.norm()));
  Iso3 X = Iso3::Identity();
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = Vec3(v[0], v[1], v[2]);
  return X;
}

std::vector<double> Times(const json& j, const std::string& where) {
  const std::vector<double> t = Numbers(j, where);
  if (t.size() < 2) throw InputError(where + ": expected at least 2 times, got " + std::to_string(t.size()));
  for (std::size_t i = 1; i < t.size(); ++i)
    if (t[i] < t[i - 1]) throw InputError(where + "[" + std::to_string(i) + "]: expected non-decreasing times");
  return t;
}

void CheckJoints(const Model& model, const std::vector<std::string>& joints, const std::string& where,
                 const std::string& request_source) {
  std::vector<std::string> model_joints;
  for (int i = 0; i < model.nq(); ++i) model_joints.push_back(model.coordinate(i).name);
  if (joints != model_joints)
    throw InputError(where + ": expected the " + std::to_string(model_joints.size()) + " joints of request '" +
                     request_source + "' (" + Join(model_joints) + "), got " + std::to_string(joints.size()) + " (" +
                     Join(joints) + ")");
}

std::string RobotUrdfPath(const MovementRequest& request) {
  const std::string path = request.robot.empty() ? movement::DefaultRobotDescriptionPath() : request.robot;
  if (fs::path(path).extension() == ".json") return movement::LoadRobotDescription(path).urdf;
  return path;
}

DrawnScene DrawScene(const Model& model, const MovementRequest& request, int l1, int l2,
                     const std::function<bool(int)>& carried) {
  DrawnScene out;
  std::map<std::string, std::string> roles;
  for (const SceneObject& o : request.scene.objects) roles[o.name] = SceneRoleName(o.role);
  const auto visuals = UrdfVisuals(RobotUrdfPath(request));
  const Rgba collision_color{1.0, 0.55, 0.0, 0.45};
  ShapeWriter shapes;
  for (int b = 1; b < model.num_bodies(); ++b) {
    const Body& body = model.body(b);
    json visual = json::array(), collision = json::array();
    const std::string role = body.is_object ? (roles.count(body.name) ? roles[body.name] : "object") : "robot";
    auto add = [&](json& list, const Geometry& g, const Rgba& color) {
      json s = shapes.Shape(g, color, out.warnings);
      if (!s.is_null()) list.push_back(std::move(s));
    };
    if (body.is_object) {
      for (const Geometry& g : body.collisions) add(visual, g, ObjectColor(body.name, role));
    } else if (auto it = visuals.find(body.name); it != visuals.end()) {
      for (const LinkVisual& v : it->second) add(visual, v.geometry, v.color);
    }
    for (const Geometry& g : body.collisions) add(collision, g, collision_color);
    if (visual.empty() && collision.empty() && b != l2) continue;
    if (b == l2) out.l2_entry = static_cast<int>(out.bodies.size());
    out.bodies.push_back(json{{"name", body.name},
                              {"role", role},
                              {"slot", b == l1 ? "L1" : b == l2 ? "L2" : ""},
                              {"carried", body.is_object && carried(b)},
                              {"visual", visual},
                              {"collision", collision}});
    out.body.push_back(b);
  }
  out.meshes = shapes.meshes();
  return out;
}

json Tracks(const std::vector<std::vector<Iso3>>& X, json& bodies) {
  json tracks = json::array();
  for (std::size_t i = 0; i < X.size(); ++i) {
    bool moves = false;
    for (const Iso3& Xi : X[i]) moves |= !Xi.isApprox(X[i].front(), 1e-9);
    json track = json::array();
    if (!moves) AppendPose(X[i].front(), track);
    else
      for (const Iso3& Xi : X[i]) AppendPose(Xi, track);
    bodies[i]["track"] = static_cast<int>(i);
    tracks.push_back(std::move(track));
  }
  return tracks;
}

json OpeningCamera(const Model& model, const MovementRequest& request, const DrawnScene& scene,
                   const std::vector<std::vector<Iso3>>& X) {
  std::map<std::string, std::string> roles;
  for (const SceneObject& o : request.scene.objects) roles[o.name] = SceneRoleName(o.role);
  Eigen::AlignedBox3d box;
  for (std::size_t i = 0; i < scene.body.size(); ++i) {
    const Body& body = model.body(scene.body[i]);
    if (body.collisions.empty()) continue;
    if (body.is_object && roles[body.name] == "table") {
      box.extend((X[i].front() * body.collisions.front().X_BG).translation());
      continue;
    }
    for (std::size_t f = 0; f < (body.is_object ? X[i].size() : 1); ++f)
      for (const Geometry& g : body.collisions) box.extend((X[i][f] * g.X_BG).translation());
  }
  const Vec3 centre = box.isEmpty() ? Vec3(0.3, 0, 0.8) : Vec3(box.center());
  const double radius = box.isEmpty() ? 1.0 : std::max(0.4, 0.5 * box.diagonal().norm() + 0.05);
  const double fov = 40.0;
  const Vec3 dir = Vec3(0.95, 0.85, 0.6).normalized();
  const Vec3 eye = centre + dir * (0.95 * radius / std::sin(fov * M_PI / 360.0));
  return json{{"position", {Round(eye.x(), 4), Round(eye.y(), 4), Round(eye.z(), 4)}},
              {"target", {Round(centre.x(), 4), Round(centre.y(), 4), Round(centre.z(), 4)}},
              {"fov", fov}};
}

}  // namespace motif::viewer::parts
