// Scene files (JSON) → Scene → bodies of a Model.
//
// ParseJson (json_input.h) reads the text with the input limits and reports syntax errors,
// number overflows and duplicate keys with their path (`objects[1] ("cup"): "pose":
// "xyz"[2]`); the validation below walks the document. Every message starts with the source
// and the entry.
#include "model/scene.h"

#include "model/error.h"
#include "model/input_limits.h"
#include "model/json_input.h"
#include "model/kinematics.h"
#include "model/safe_io.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>

namespace motif {
namespace {

using Json = nlohmann::json;

std::string Quote(const std::string& s) { return "\"" + s + "\""; }

std::string FormatDouble(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

// ---- validation of the DOM ----

// `where` is the full prefix of a message: "file: objects[2] ("tray"): "shapes"[0]".
[[noreturn]] void Fail(const std::string& where, const std::string& what) { throw InputError(where + ": " + what); }

std::string TypeName(const Json& j) { return j.type_name(); }

void CheckKeys(const Json& obj, const std::string& where, std::initializer_list<const char*> allowed) {
  for (const auto& [key, value] : obj.items()) {
    bool ok = false;
    for (const char* a : allowed) ok |= key == a;
    if (ok) continue;
    std::string list;
    for (const char* a : allowed) list += (list.empty() ? "" : ", ") + Quote(a);
    Fail(where, "unknown field " + Quote(key) + " (expected one of " + list + ")");
  }
}

const Json& RequireObject(const Json& j, const std::string& where) {
  if (!j.is_object()) Fail(where, "expected a JSON object {...}, got " + TypeName(j));
  return j;
}

double Number(const Json& j, const std::string& where) {
  if (!j.is_number()) Fail(where, "expected a number, got " + TypeName(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) Fail(where, "expected a finite number");
  return v;
}

// A number with |x| <= limit (input_limits.h), named in the message.
double Bounded(const Json& j, const std::string& where, double limit, const char* limit_name) {
  const double v = Number(j, where);
  if (std::abs(v) > limit)
    Fail(where, "expected |x| <= " + FormatDouble(limit) + " (" + limit_name + "), got " + FormatDouble(v));
  return v;
}

// Coordinates (positions in m, angles in rad, quaternion entries): |x| <= kMaxCoordinate.
Eigen::VectorXd Numbers(const Json& j, std::size_t n, const std::string& where) {
  if (!j.is_array() || j.size() != n)
    Fail(where, "expected an array of " + std::to_string(n) + " numbers, got " +
                    (j.is_array() ? std::to_string(j.size()) + " entries" : TypeName(j)));
  Eigen::VectorXd v(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i)
    v[static_cast<Eigen::Index>(i)] =
        Bounded(j[i], where + "[" + std::to_string(i) + "]", limits::kMaxCoordinate, "limits::kMaxCoordinate");
  return v;
}

double Positive(const Json& obj, const char* key, const std::string& where) {
  if (!obj.contains(key)) Fail(where, "expected " + Quote(key) + " (a number > 0)");
  const double v = Number(obj[key], where + ": " + Quote(key));
  if (!(v > 0.0)) Fail(where, "expected " + Quote(key) + " > 0, got " + FormatDouble(v));
  return v;
}

// A shape size (m): kMinShapeSize <= v <= kMaxShapeSize, so that the collision library never
// sees a degenerate or absurd shape (libccd crashes on a box of 1e300).
void CheckShapeSize(double v, const std::string& where, const std::string& field) {
  if (v < limits::kMinShapeSize || v > limits::kMaxShapeSize)
    Fail(where, "expected " + field + " in [" + FormatDouble(limits::kMinShapeSize) + ", " +
                    FormatDouble(limits::kMaxShapeSize) + "] m (limits::kMinShapeSize, kMaxShapeSize), got " +
                    FormatDouble(v));
}

// {"xyz": [x, y, z], "rpy": [r, p, y]} or {"xyz": [...], "quat": [w, x, y, z]}.
Iso3 Pose(const Json& j, const std::string& where) {
  RequireObject(j, where);
  CheckKeys(j, where, {"xyz", "rpy", "quat"});
  Iso3 X = Iso3::Identity();
  if (j.contains("xyz")) X.translation() = Numbers(j["xyz"], 3, where + ": \"xyz\"");
  if (j.contains("rpy") && j.contains("quat")) Fail(where, "expected either \"rpy\" or \"quat\", not both");
  if (j.contains("rpy")) {
    const Eigen::VectorXd rpy = Numbers(j["rpy"], 3, where + ": \"rpy\"");
    X.linear() = (Eigen::AngleAxisd(rpy[2], Vec3::UnitZ()) * Eigen::AngleAxisd(rpy[1], Vec3::UnitY()) *
                  Eigen::AngleAxisd(rpy[0], Vec3::UnitX()))
                     .toRotationMatrix();
  } else if (j.contains("quat")) {
    const Eigen::VectorXd w = Numbers(j["quat"], 4, where + ": \"quat\"");
    const double norm = w.norm();
    if (std::abs(norm - 1.0) > 1e-6)
      Fail(where + ": \"quat\"", "expected a unit quaternion [w, x, y, z] (norm 1 within 1e-6), got norm " +
                                     FormatDouble(norm));
    X.linear() = Eigen::Quaterniond(w[0], w[1], w[2], w[3]).normalized().toRotationMatrix();
  }
  return X;
}

Geometry Shape(const Json& j, const std::string& where) {
  RequireObject(j, where);
  if (!j.contains("type") || !j["type"].is_string())
    Fail(where, "expected \"type\": \"box\", \"sphere\", \"cylinder\" or \"capsule\"");
  const std::string type = j["type"].get<std::string>();
  Geometry g;
  if (type == "box") {
    CheckKeys(j, where, {"type", "size", "pose"});
    if (!j.contains("size")) Fail(where, "expected \"size\": [x, y, z] (full extents, each > 0)");
    g.kind = Geometry::Kind::kBox;
    g.size = Numbers(j["size"], 3, where + ": \"size\"");
    for (int i = 0; i < 3; ++i)
      if (!(g.size[i] > 0.0))
        Fail(where, "expected \"size\" entries > 0, got " + FormatDouble(g.size[i]) + " at [" + std::to_string(i) + "]");
    for (int i = 0; i < 3; ++i) CheckShapeSize(g.size[i], where, "\"size\"[" + std::to_string(i) + "]");
  } else if (type == "sphere") {
    CheckKeys(j, where, {"type", "radius", "pose"});
    g.kind = Geometry::Kind::kSphere;
    g.size = Vec3(Positive(j, "radius", where), 0.0, 0.0);
    CheckShapeSize(g.size.x(), where, "\"radius\"");
  } else if (type == "cylinder" || type == "capsule") {
    CheckKeys(j, where, {"type", "radius", "length", "pose"});
    g.kind = type == "cylinder" ? Geometry::Kind::kCylinder : Geometry::Kind::kCapsule;
    const double radius = Positive(j, "radius", where);
    g.size = Vec3(radius, Positive(j, "length", where), 0.0);
    CheckShapeSize(g.size.x(), where, "\"radius\"");
    CheckShapeSize(g.size.y(), where, "\"length\"");
  } else {
    Fail(where, "unknown shape type " + Quote(type) + " (expected \"box\", \"sphere\", \"cylinder\" or \"capsule\")");
  }
  if (j.contains("pose")) g.X_BG = Pose(j["pose"], where + ": \"pose\"");
  return g;
}

SceneObject Object(const Json& j, const std::string& entry) {
  // `entry` is "file: objects[i]"; the name joins it as soon as it is known.
  RequireObject(j, entry);
  if (!j.contains("name") || !j["name"].is_string() || j["name"].get<std::string>().empty())
    Fail(entry, "expected \"name\" (a non-empty string)");
  SceneObject o;
  o.name = j["name"].get<std::string>();
  const std::string where = entry + " (" + Quote(o.name) + ")";
  CheckKeys(j, where, {"name", "role", "shapes", "pose", "parent", "grasp", "saliency", "mass", "symmetry"});
  if (o.name == "world") Fail(where, "the name \"world\" is reserved for the root frame");

  if (j.contains("role")) {
    if (!j["role"].is_string()) Fail(where + ": \"role\"", "expected a string, got " + TypeName(j["role"]));
    const std::string role = j["role"].get<std::string>();
    if (role == "object")
      o.role = SceneRole::kObject;
    else if (role == "obstacle")
      o.role = SceneRole::kObstacle;
    else if (role == "table")
      o.role = SceneRole::kTable;
    else
      Fail(where + ": \"role\"", "expected \"object\", \"obstacle\" or \"table\", got " + Quote(role));
  }

  if (!j.contains("shapes")) Fail(where, "expected \"shapes\" (an array of at least one shape)");
  const Json& shapes = j["shapes"];
  if (!shapes.is_array() || shapes.empty())
    Fail(where + ": \"shapes\"", "expected an array of at least one shape, got " +
                                     (shapes.is_array() ? std::string("an empty array") : TypeName(shapes)));
  if (shapes.size() > static_cast<std::size_t>(limits::kMaxShapesPerObject))
    Fail(where + ": \"shapes\"", "expected at most " + std::to_string(limits::kMaxShapesPerObject) +
                                     " shapes (limits::kMaxShapesPerObject), got " + std::to_string(shapes.size()));
  for (std::size_t k = 0; k < shapes.size(); ++k)
    o.shapes.push_back(Shape(shapes[k], where + ": \"shapes\"[" + std::to_string(k) + "]"));

  if (!j.contains("pose")) Fail(where, "expected \"pose\" (the object frame in its parent's frame)");
  o.X_PO = Pose(j["pose"], where + ": \"pose\"");

  if (j.contains("parent")) {
    if (!j["parent"].is_string() || j["parent"].get<std::string>().empty())
      Fail(where + ": \"parent\"", "expected \"world\" or the name of another object");
    o.parent = j["parent"].get<std::string>();
  }
  if (j.contains("grasp")) o.X_OGrasp = Pose(j["grasp"], where + ": \"grasp\"");
  if (j.contains("saliency")) {
    o.saliency = Number(j["saliency"], where + ": \"saliency\"");
    if (o.saliency < 0.0 || o.saliency > 1.0)
      Fail(where + ": \"saliency\"", "expected a number in [0, 1], got " + FormatDouble(o.saliency));
  }
  if (j.contains("mass")) {
    o.mass = Positive(j, "mass", where);
    if (o.mass > limits::kMaxMass)
      Fail(where + ": \"mass\"", "expected at most " + FormatDouble(limits::kMaxMass) +
                                     " kg (limits::kMaxMass), got " + FormatDouble(o.mass));
  }
  if (j.contains("symmetry")) {
    const std::string sym = j["symmetry"].is_string() ? j["symmetry"].get<std::string>() : "";
    if (sym == "none") o.symmetry = ObjectSymmetry::kNone;
    else if (sym == "axial") o.symmetry = ObjectSymmetry::kAxial;
    else if (sym == "spherical") o.symmetry = ObjectSymmetry::kSpherical;
    else Fail(where + ": \"symmetry\"", "expected \"none\", \"axial\" or \"spherical\", got " + j["symmetry"].dump());
  }
  return o;
}

std::string Entry(const std::string& source, std::size_t i, const std::string& name) {
  return source + ": objects[" + std::to_string(i) + "]" + (name.empty() ? "" : " (" + Quote(name) + ")");
}

// Parents must be "world" or another object; the parent chains must end at the world.
void CheckHierarchy(const Scene& scene) {
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const std::string& name = scene.objects[i].name;
    const auto [it, fresh] = index.emplace(name, i);
    if (!fresh)
      Fail(Entry(scene.source, i, name), "duplicate object name (first used by objects[" + std::to_string(it->second) + "])");
  }
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    if (o.parent != "world" && !index.count(o.parent))
      Fail(Entry(scene.source, i, o.name) + ": \"parent\"",
           "unknown object " + Quote(o.parent) + " (expected \"world\" or the name of another object of this scene)");
  }
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    std::string chain = scene.objects[i].name;
    std::size_t cur = i;
    for (std::size_t steps = 0; scene.objects[cur].parent != "world"; ++steps) {
      cur = index.at(scene.objects[cur].parent);
      chain += " -> " + scene.objects[cur].name;
      if (cur == i || steps > scene.objects.size())
        Fail(Entry(scene.source, i, scene.objects[i].name) + ": \"parent\"",
             "the parents form a cycle (" + chain + "); expected a chain that ends at \"world\"");
    }
  }
}

// Inertia about the centre of a primitive of mass m, in the primitive's own axes.
Mat3 PrimitiveInertia(const Geometry& g, double m) {
  const Vec3& s = g.size;
  Vec3 d = Vec3::Zero();
  switch (g.kind) {
    case Geometry::Kind::kBox:
      d = m / 12.0 * Vec3(s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(), s.x() * s.x() + s.y() * s.y());
      break;
    case Geometry::Kind::kSphere:
      d.setConstant(0.4 * m * s.x() * s.x());
      break;
    case Geometry::Kind::kCylinder: {
      const double r = s.x(), h = s.y();
      const double a = m * (3.0 * r * r + h * h) / 12.0;
      d = Vec3(a, a, 0.5 * m * r * r);
      break;
    }
    case Geometry::Kind::kCapsule: {
      // Cylinder of length h plus two hemispheres, mass shared by volume.
      const double r = s.x(), h = s.y();
      const double v_cyl = h, v_caps = 4.0 / 3.0 * r;  // both divided by pi r^2
      const double mc = m * v_cyl / (v_cyl + v_caps), ms = m - mc;
      const double a = mc * (h * h / 12.0 + r * r / 4.0) + ms * (0.4 * r * r + h * h / 4.0 + 3.0 * h * r / 8.0);
      d = Vec3(a, a, mc * r * r / 2.0 + ms * 0.4 * r * r);
      break;
    }
    case Geometry::Kind::kMesh:
      break;  // scenes have no meshes
  }
  return d.asDiagonal();
}

}  // namespace

Scene ParseScene(const std::string& json_text, const std::string& source) {
  return ParseScene(ParseJson(json_text, source), source);
}

Scene ParseScene(const Json& root, const std::string& source) {
  RequireObject(root, source);
  CheckKeys(root, source, {"name", "description", "robot", "objects"});

  Scene scene;
  scene.source = source;
  if (root.contains("name")) {
    if (!root["name"].is_string() || root["name"].get<std::string>().empty())
      Fail(source + ": name", "expected a non-empty string");
    scene.name = root["name"].get<std::string>();
  } else {
    scene.name = std::filesystem::path(source).stem().string();
  }
  if (root.contains("description")) {
    if (!root["description"].is_string()) Fail(source + ": description", "expected a string");
    scene.description = root["description"].get<std::string>();
  }
  if (root.contains("robot")) {
    const std::string where = source + ": robot";
    const Json& robot = RequireObject(root["robot"], where);
    CheckKeys(robot, where, {"q0"});
    if (robot.contains("q0")) {
      const Json& q0 = RequireObject(robot["q0"], where + ".q0");
      for (const auto& [joint, value] : q0.items())
        scene.q0[joint] = Bounded(value, where + ".q0: " + Quote(joint), limits::kMaxJointRange, "limits::kMaxJointRange");
    }
  }
  if (!root.contains("objects")) Fail(source, "expected \"objects\" (an array, may be empty)");
  const Json& objects = root["objects"];
  if (!objects.is_array()) Fail(source + ": objects", "expected an array, got " + TypeName(objects));
  if (objects.size() > static_cast<std::size_t>(limits::kMaxSceneObjects))
    Fail(source + ": objects", "expected at most " + std::to_string(limits::kMaxSceneObjects) +
                                   " objects (limits::kMaxSceneObjects), got " + std::to_string(objects.size()));
  for (std::size_t i = 0; i < objects.size(); ++i) scene.objects.push_back(Object(objects[i], Entry(source, i, "")));
  CheckHierarchy(scene);
  return scene;
}

Scene LoadScene(const std::string& path) { return ParseScene(ReadInputFile(path, "scene file"), path); }

void AddScene(Model& model, const Scene& scene) {
  const std::size_t n = scene.objects.size();
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < n; ++i) {
    const SceneObject& o = scene.objects[i];
    if (model.FindBody(o.name) >= 0)
      Fail(Entry(scene.source, i, o.name),
           "the name is already a body of model " + Quote(model.name()) + " (expected a new name)");
    if (!index.emplace(o.name, i).second) Fail(Entry(scene.source, i, o.name), "duplicate object name");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const SceneObject& o = scene.objects[i];
    if (o.parent != "world" && !index.count(o.parent))
      Fail(Entry(scene.source, i, o.name) + ": \"parent\"",
           "unknown object " + Quote(o.parent) + " (expected \"world\" or another object of this scene)");
  }
  // Parents first: add whatever has its parent in place until nothing is left.
  std::vector<bool> added(n, false);
  for (std::size_t remaining = n; remaining > 0;) {
    bool progress = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (added[i]) continue;
      const SceneObject& o = scene.objects[i];
      const int parent = o.parent == "world" ? 0 : (added[index.at(o.parent)] ? model.FindBody(o.parent) : -1);
      if (parent < 0) continue;
      Body b;
      b.name = o.name;
      b.parent = parent;
      b.joint.name = o.name + "_joint";
      b.joint.type = JointType::kFixed;
      b.joint.X_PJ = o.X_PO;
      b.inertial.mass = o.mass;
      if (!o.shapes.empty()) {
        const Geometry& g = o.shapes.front();
        b.inertial.com = g.X_BG.translation();
        b.inertial.inertia = g.X_BG.linear() * PrimitiveInertia(g, o.mass) * g.X_BG.linear().transpose();
      }
      b.collisions = o.shapes;
      b.is_object = true;
      b.saliency = o.saliency;
      b.X_BGrasp = o.X_OGrasp;
      model.AddBody(std::move(b));
      added[i] = true;
      --remaining;
      progress = true;
    }
    if (!progress) {
      for (std::size_t i = 0; i < n; ++i)
        if (!added[i])
          Fail(Entry(scene.source, i, scene.objects[i].name) + ": \"parent\"",
               "the parents form a cycle; expected a chain that ends at \"world\"");
    }
  }
}

Eigen::VectorXd SceneStartConfiguration(const Model& model, const Scene& scene) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
  for (const auto& [joint, value] : scene.q0) {
    const int i = model.FindCoordinate(joint);
    if (i < 0)
      throw InputError(scene.source + ": robot.q0: " + Quote(joint) +
                       " is not a coordinate of model " + Quote(model.name()) +
                       " (expected the name of a moving, non-mimic joint)");
    if (!std::isfinite(value))
      throw InputError(scene.source + ": robot.q0: " + Quote(joint) + ": expected a finite number");
    q[i] = value;
  }
  ClampToLimits(model, q);
  return q;
}

const char* SceneRoleName(SceneRole role) {
  switch (role) {
    case SceneRole::kObject: return "object";
    case SceneRole::kObstacle: return "obstacle";
    case SceneRole::kTable: return "table";
  }
  return "?";
}

std::string SceneDirectory() { return std::string(MOTIF_ASSET_DIR) + "/scenes"; }

std::string DefaultScenePath() { return SceneDirectory() + "/stack_left.json"; }

}  // namespace motif
