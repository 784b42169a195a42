// URDF → Model. urdfdom parses the links and joints; tinyxml2 gives what urdfdom does not:
// the document order of the joints (urdfdom keeps them in a std::map), precise messages for
// the common mistakes, with line numbers, and the check of every value motif uses (urdfdom
// only logs a value it cannot parse and drops the element: a link would silently lose its
// inertia and its collision shapes).
#include "model/error.h"
#include "model/input_limits.h"
#include "model/model.h"
#include "model/safe_io.h"

#include <Eigen/Eigenvalues>

#include <tinyxml2.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <queue>
#include <set>
#include <sstream>

namespace motif {
namespace {

Iso3 ToIso(const urdf::Pose& pose) {
  Iso3 X = Iso3::Identity();
  double x, y, z, w;
  pose.rotation.getQuaternion(x, y, z, w);
  X.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  X.translation() = Vec3(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

std::string ResolveMesh(const std::string& filename, const std::string& urdf_dir, const LoadOptions& options) {
  const std::string pkg = "package://";
  const std::string file = "file://";
  if (filename.rfind(pkg, 0) == 0) {
    const std::string rest = filename.substr(pkg.size());
    const auto slash = rest.find('/');
    const std::string rel = slash == std::string::npos ? rest : rest.substr(slash + 1);
    const std::string base = options.package_dir.empty() ? urdf_dir : options.package_dir;
    return (std::filesystem::path(base) / rel).string();
  }
  if (filename.rfind(file, 0) == 0) return filename.substr(file.size());
  if (std::filesystem::path(filename).is_relative()) return (std::filesystem::path(urdf_dir) / filename).string();
  return filename;
}

// ---- values checked by motif itself ----

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Where a value sits: "robot.urdf line 12: link 'forearm': <inertial>: <mass value>".
struct Site {
  std::string prefix;  // "robot.urdf line 12: link 'forearm'"
  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw InputError(prefix + ": " + field + ": " + what);
  }
};

Site SiteOf(const std::string& source, const tinyxml2::XMLElement* e, const std::string& owner) {
  return Site{source + " line " + std::to_string(e->GetLineNum()) + ": " + owner};
}

// Space-separated numbers of an attribute; exactly `n` of them, each finite with |x| <= limit.
std::vector<double> Numbers(const char* text, int n, double limit, const Site& site, const std::string& field) {
  const std::string t = text ? text : "";
  std::vector<double> out;
  std::size_t i = 0;
  while (true) {
    while (i < t.size() && std::isspace(static_cast<unsigned char>(t[i]))) ++i;
    if (i >= t.size()) break;
    std::size_t j = i;
    while (j < t.size() && !std::isspace(static_cast<unsigned char>(t[j]))) ++j;
    const char* b = t.data() + i;
    const char* e = t.data() + j;
    if (*b == '+') ++b;
    double v = 0.0;
    const auto res = std::from_chars(b, e, v);
    if (res.ec != std::errc() || res.ptr != e || !std::isfinite(v))
      site.Fail(field, "expected " + std::to_string(n) + " finite number" + (n == 1 ? "" : "s") + ", got '" + t + "'");
    out.push_back(v);
    i = j;
  }
  if (static_cast<int>(out.size()) != n)
    site.Fail(field, "expected " + std::to_string(n) + " number" + (n == 1 ? "" : "s") + ", got '" + t + "'");
  for (double v : out)
    if (std::abs(v) > limit) site.Fail(field, "expected |x| <= " + Num(limit) + ", got " + Num(v));
  return out;
}

// An optional attribute: nullopt if absent.
std::optional<std::vector<double>> Optional(const tinyxml2::XMLElement* e, const char* attr, int n, double limit,
                                            const Site& site, const std::string& field) {
  if (!e) return std::nullopt;
  const char* a = e->Attribute(attr);
  if (!a) return std::nullopt;
  return Numbers(a, n, limit, site, field);
}

// A required attribute.
std::vector<double> Required(const tinyxml2::XMLElement* e, const char* attr, int n, double limit, const Site& site,
                             const std::string& field) {
  const char* a = e ? e->Attribute(attr) : nullptr;
  if (!a) site.Fail(field, "is missing (expected " + std::to_string(n) + " number" + (n == 1 ? ")" : "s)"));
  return Numbers(a, n, limit, site, field);
}

void CheckOrigin(const tinyxml2::XMLElement* parent, const Site& site, const std::string& where) {
  const tinyxml2::XMLElement* o = parent->FirstChildElement("origin");
  Optional(o, "xyz", 3, limits::kMaxCoordinate, site, where + "<origin xyz>");
  Optional(o, "rpy", 3, limits::kMaxCoordinate, site, where + "<origin rpy>");
}

void CheckSizes(const std::vector<double>& v, const Site& site, const std::string& field, const char* unit) {
  for (double x : v)
    if (x < limits::kMinShapeSize || x > limits::kMaxShapeSize)
      site.Fail(field, "expected values in [" + Num(limits::kMinShapeSize) + ", " + Num(limits::kMaxShapeSize) + "]" +
                           unit + " (limits::kMinShapeSize, kMaxShapeSize), got " + Num(x));
}

void CheckGeometry(const tinyxml2::XMLElement* shape, const Site& site, const std::string& where) {
  const tinyxml2::XMLElement* g = shape->FirstChildElement("geometry");
  if (!g) site.Fail(where + "<geometry>", "is missing");
  const tinyxml2::XMLElement* kind = g->FirstChildElement();
  if (!kind) site.Fail(where + "<geometry>", "expected <box>, <cylinder>, <sphere> or <mesh>");
  const std::string k = kind->Name();
  const std::string w = where + "<geometry>: <" + k;
  if (k == "box") {
    CheckSizes(Required(kind, "size", 3, limits::kMaxShapeSize, site, w + " size>"), site, w + " size>", " m");
  } else if (k == "sphere") {
    CheckSizes(Required(kind, "radius", 1, limits::kMaxShapeSize, site, w + " radius>"), site, w + " radius>", " m");
  } else if (k == "cylinder") {
    CheckSizes(Required(kind, "radius", 1, limits::kMaxShapeSize, site, w + " radius>"), site, w + " radius>", " m");
    CheckSizes(Required(kind, "length", 1, limits::kMaxShapeSize, site, w + " length>"), site, w + " length>", " m");
  } else if (k == "mesh") {
    const char* file = kind->Attribute("filename");
    if (!file || std::string(file).find_first_not_of(" \t\r\n") == std::string::npos)
      site.Fail(w + " filename>", "expected a mesh file name, got an empty one");
    if (const auto scale = Optional(kind, "scale", 3, limits::kMaxShapeSize, site, w + " scale>"))
      CheckSizes(*scale, site, w + " scale>", "");
  } else {
    site.Fail(where + "<geometry>", "unknown shape <" + k + "> (expected box, cylinder, sphere or mesh)");
  }
}

void CheckLink(const tinyxml2::XMLElement* l, const std::string& source) {
  const Site site = SiteOf(source, l, "link '" + std::string(l->Attribute("name")) + "'");
  if (const tinyxml2::XMLElement* in = l->FirstChildElement("inertial")) {
    const Site s = SiteOf(source, in, "link '" + std::string(l->Attribute("name")) + "'");
    CheckOrigin(in, s, "<inertial>: ");
    const tinyxml2::XMLElement* mass = in->FirstChildElement("mass");
    if (!mass) s.Fail("<inertial>: <mass>", "is missing");
    const double m = Required(mass, "value", 1, limits::kMaxMass, s, "<inertial>: <mass value>")[0];
    if (m < 0.0) s.Fail("<inertial>: <mass value>", "expected a mass >= 0 kg, got " + Num(m));
    const tinyxml2::XMLElement* inertia = in->FirstChildElement("inertia");
    if (!inertia) s.Fail("<inertial>: <inertia>", "is missing");
    double v[6];
    const char* names[6] = {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"};
    for (int i = 0; i < 6; ++i)
      v[i] = Required(inertia, names[i], 1, limits::kMaxInertia, s, std::string("<inertial>: <inertia ") + names[i] + ">")[0];
    for (int i : {0, 3, 5})
      if (v[i] < 0.0)
        s.Fail(std::string("<inertial>: <inertia ") + names[i] + ">", "expected a moment >= 0 kg m^2, got " + Num(v[i]));
    Mat3 I;
    I << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
    const double scale = std::max(1e-12, I.cwiseAbs().maxCoeff());
    const double min_eig = Eigen::SelfAdjointEigenSolver<Mat3>(I, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
    if (min_eig < -1e-6 * scale)
      s.Fail("<inertial>: <inertia>", "expected a positive semi-definite inertia matrix, got an eigenvalue of " +
                                          Num(min_eig) + " kg m^2");
  }
  for (auto* c = l->FirstChildElement("collision"); c; c = c->NextSiblingElement("collision")) {
    const Site s = SiteOf(source, c, site.prefix.substr(site.prefix.rfind("link '")));
    CheckOrigin(c, s, "<collision>: ");
    CheckGeometry(c, s, "<collision>: ");
  }
}

void CheckJoint(const tinyxml2::XMLElement* j, const std::string& source, const std::string& name,
                const std::string& type) {
  const Site s = SiteOf(source, j, "joint '" + name + "'");
  CheckOrigin(j, s, "");
  if (const auto axis = Optional(j->FirstChildElement("axis"), "xyz", 3, limits::kMaxCoordinate, s, "<axis xyz>")) {
    const Vec3 a((*axis)[0], (*axis)[1], (*axis)[2]);
    if (type != "fixed" && a.norm() < 1e-9) s.Fail("<axis xyz>", "expected a non-zero axis, got '0 0 0'");
  }
  if (const tinyxml2::XMLElement* lim = j->FirstChildElement("limit")) {
    const auto lower = Optional(lim, "lower", 1, limits::kMaxJointRange, s, "<limit lower>");
    const auto upper = Optional(lim, "upper", 1, limits::kMaxJointRange, s, "<limit upper>");
    if (type != "continuous" && lower && upper && (*lower)[0] > (*upper)[0])
      s.Fail("<limit>", "lower limit " + Num((*lower)[0]) + " is above upper limit " + Num((*upper)[0]));
    for (const char* attr : {"velocity", "effort"}) {
      const auto v = Optional(lim, attr, 1, limits::kMaxJointRate, s, std::string("<limit ") + attr + ">");
      if (v && (*v)[0] < 0.0) s.Fail(std::string("<limit ") + attr + ">", "expected a value >= 0, got " + Num((*v)[0]));
    }
  }
  if (const tinyxml2::XMLElement* m = j->FirstChildElement("mimic")) {
    Optional(m, "multiplier", 1, limits::kMaxJointRange, s, "<mimic multiplier>");
    Optional(m, "offset", 1, limits::kMaxJointRange, s, "<mimic offset>");
  }
}

struct XmlJoint {
  std::string name, type, parent, child, mimic;
  int line = 0;
};

// Reads the top-level <joint> elements in document order and checks what urdfdom would
// reject with a vague message (or accept silently).
std::vector<XmlJoint> ScanJoints(const std::string& xml, const std::string& source) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
    throw InputError(source + ": malformed XML at line " + std::to_string(doc.ErrorLineNum()) + ": " +
                     (doc.ErrorStr() ? doc.ErrorStr() : "parse error"));
  }
  const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  if (!robot) throw InputError(source + ": expected a <robot> root element");
  std::vector<XmlJoint> joints;
  std::set<std::string> links;
  int num_joints = 0;
  for (auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint"))
    if (++num_joints > limits::kMaxJoints)
      throw InputError(source + ": more than " + std::to_string(limits::kMaxJoints) +
                       " joints (limits::kMaxJoints); expected a smaller robot");
  for (auto* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    const char* n = l->Attribute("name");
    if (!n) throw InputError(source + ": <link> without a name at line " + std::to_string(l->GetLineNum()));
    if (!links.insert(n).second)
      throw InputError(source + ": duplicate link '" + std::string(n) + "' at line " + std::to_string(l->GetLineNum()));
    if (links.size() > static_cast<std::size_t>(limits::kMaxJoints) + 1)
      throw InputError(source + ": more than " + std::to_string(limits::kMaxJoints + 1) +
                       " links (limits::kMaxJoints + 1); expected a smaller robot");
    CheckLink(l, source);
  }
  std::map<std::string, std::string> parent_of;
  for (auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    XmlJoint xj;
    xj.line = j->GetLineNum();
    const std::string where = source + " line " + std::to_string(xj.line);
    const char* n = j->Attribute("name");
    const char* t = j->Attribute("type");
    if (!n) throw InputError(where + ": <joint> without a name");
    xj.name = n;
    if (!t) throw InputError(where + ": joint '" + xj.name + "' has no type");
    xj.type = t;
    auto* p = j->FirstChildElement("parent");
    auto* c = j->FirstChildElement("child");
    if (!p || !p->Attribute("link") || !c || !c->Attribute("link"))
      throw InputError(where + ": joint '" + xj.name + "' needs <parent link=...> and <child link=...>");
    xj.parent = p->Attribute("link");
    xj.child = c->Attribute("link");
    if (!links.count(xj.parent))
      throw InputError(where + ": joint '" + xj.name + "' names unknown parent link '" + xj.parent + "'");
    if (!links.count(xj.child))
      throw InputError(where + ": joint '" + xj.name + "' names unknown child link '" + xj.child + "'");
    if ((xj.type == "revolute" || xj.type == "prismatic") && !j->FirstChildElement("limit"))
      throw InputError(where + ": " + xj.type + " joint '" + xj.name +
                       "' has no <limit> (expected lower, upper, effort and velocity)");
    if (xj.type != "revolute" && xj.type != "prismatic" && xj.type != "continuous" && xj.type != "fixed")
      throw InputError(where + ": joint '" + xj.name + "' has type '" + xj.type +
                       "'; supported are revolute, continuous, prismatic and fixed");
    CheckJoint(j, source, xj.name, xj.type);
    if (auto* m = j->FirstChildElement("mimic"); m && m->Attribute("joint")) xj.mimic = m->Attribute("joint");
    if (parent_of.count(xj.child))
      throw InputError(where + ": link '" + xj.child + "' has two parents ('" + parent_of[xj.child] + "' and '" +
                       xj.parent + "')");
    parent_of[xj.child] = xj.parent;
    joints.push_back(xj);
  }
  // Cycle check: walk up from every link, stopping at links already known to reach a root
  // (linear in the number of links, also for a long chain).
  std::set<std::string> reaches_root;
  for (const auto& [child, parent] : parent_of) {
    std::vector<std::string> path{child};
    std::set<std::string> on_path{child};
    std::string cur = parent;
    while (!reaches_root.count(cur) && parent_of.count(cur)) {
      if (!on_path.insert(cur).second) throw InputError(source + ": the joints form a cycle through link '" + cur + "'");
      path.push_back(cur);
      cur = parent_of[cur];
    }
    if (cur == child) throw InputError(source + ": the joints form a cycle through link '" + child + "'");
    reaches_root.insert(path.begin(), path.end());
  }
  int roots = 0;
  std::string root_names;
  for (const auto& l : links)
    if (!parent_of.count(l)) {
      ++roots;
      root_names += (root_names.empty() ? "" : ", ") + l;
    }
  if (roots != 1)
    throw InputError(source + ": expected exactly one root link, found " + std::to_string(roots) +
                     (roots ? " (" + root_names + ")" : " (the joints form a cycle)"));
  return joints;
}

}  // namespace

Model ParseUrdf(const std::string& xml, const std::string& source, const LoadOptions& options) {
  const std::vector<XmlJoint> xml_joints = ScanJoints(xml, source);
  urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf) throw InputError(source + ": urdfdom rejected the robot description (see its message above)");

  const std::string urdf_dir =
      source.empty() ? "." : std::filesystem::absolute(std::filesystem::path(source)).parent_path().string();
  Model model;
  model.set_name(urdf->getName());
  model.set_root_name(urdf->getRoot()->name);

  auto fill_link = [&](Body& b, const urdf::Link& link) {
    if (link.inertial) {
      const Iso3 X = ToIso(link.inertial->origin);
      b.inertial.mass = link.inertial->mass;
      b.inertial.com = X.translation();
      Mat3 I;
      I << link.inertial->ixx, link.inertial->ixy, link.inertial->ixz, link.inertial->ixy, link.inertial->iyy,
          link.inertial->iyz, link.inertial->ixz, link.inertial->iyz, link.inertial->izz;
      b.inertial.inertia = X.linear() * I * X.linear().transpose();
    }
    for (const auto& col : link.collision_array) {
      if (!col || !col->geometry) continue;
      Geometry g;
      g.X_BG = ToIso(col->origin);
      switch (col->geometry->type) {
        case urdf::Geometry::BOX: {
          auto* box = static_cast<const urdf::Box*>(col->geometry.get());
          g.kind = Geometry::Kind::kBox;
          g.size = Vec3(box->dim.x, box->dim.y, box->dim.z);
          break;
        }
        case urdf::Geometry::SPHERE:
          g.kind = Geometry::Kind::kSphere;
          g.size = Vec3(static_cast<const urdf::Sphere*>(col->geometry.get())->radius, 0, 0);
          break;
        case urdf::Geometry::CYLINDER: {
          auto* c = static_cast<const urdf::Cylinder*>(col->geometry.get());
          g.kind = Geometry::Kind::kCylinder;
          g.size = Vec3(c->radius, c->length, 0);
          break;
        }
        case urdf::Geometry::MESH: {
          auto* m = static_cast<const urdf::Mesh*>(col->geometry.get());
          g.kind = Geometry::Kind::kMesh;
          g.mesh = ResolveMesh(m->filename, urdf_dir, options);
          // A directory, FIFO or device named as a mesh would be read forever or fail deep
          // inside the collision model: name it here (a missing file is the collision model's).
          std::error_code ec;
          const auto st = std::filesystem::status(g.mesh, ec);
          if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
            throw InputError(source + ": link '" + link.name + "': <collision>: <mesh filename>: '" + g.mesh + "' is " +
                             (std::filesystem::is_directory(st) ? "a directory" : "not a regular file") +
                             ", expected a mesh file");
          g.size = Vec3(m->scale.x, m->scale.y, m->scale.z);
          break;
        }
        default: continue;
      }
      b.collisions.push_back(g);
    }
  };
  fill_link(model.mutable_body(0), *urdf->getRoot());

  // Add bodies parent-first, always taking the earliest joint in the document whose parent
  // (and mimic master, when coupled) is present; then renumber the coordinates in document
  // order. A min-heap of ready joints keeps this O(n log n) (a long chain stays fast).
  std::map<std::string, std::vector<std::size_t>> by_parent;  // link -> joints hanging from it
  std::map<std::string, std::vector<std::size_t>> by_master;  // master joint -> waiting mimics
  std::map<std::string, const XmlJoint*> by_name;
  for (std::size_t k = 0; k < xml_joints.size(); ++k) {
    by_parent[xml_joints[k].parent].push_back(k);
    by_name.emplace(xml_joints[k].name, &xml_joints[k]);
  }
  std::priority_queue<std::size_t, std::vector<std::size_t>, std::greater<>> ready;
  for (std::size_t k : by_parent[urdf->getRoot()->name]) ready.push(k);
  std::set<std::string> coords_present;
  std::vector<bool> added(xml_joints.size(), false);
  std::size_t remaining = xml_joints.size();
  while (!ready.empty()) {
    const std::size_t k = ready.top();
    ready.pop();
    if (added[k]) continue;
    const XmlJoint& xj = xml_joints[k];
    const bool mimic = options.couple_mimic && !xj.mimic.empty();
    if (mimic && !coords_present.count(xj.mimic)) {
      const auto master = by_name.find(xj.mimic);
      if (master == by_name.end() || master->second->type == "fixed")
        throw InputError(source + " line " + std::to_string(xj.line) + ": joint '" + xj.name + "' mimics '" +
                         xj.mimic + "', which is not a moving joint of this robot");
      by_master[xj.mimic].push_back(k);  // ready again once its master has a coordinate
      continue;
    }
    const urdf::JointConstSharedPtr uj = urdf->getJoint(xj.name);
    const urdf::LinkConstSharedPtr child = urdf->getLink(xj.child);
    if (!uj || !child) throw InputError(source + ": joint '" + xj.name + "' was not parsed by urdfdom");
    Body b;
    b.name = xj.child;
    b.parent = model.FindBody(xj.parent);
    Joint& j = b.joint;
    j.name = xj.name;
    j.X_PJ = ToIso(uj->parent_to_joint_origin_transform);
    j.axis = Vec3(uj->axis.x, uj->axis.y, uj->axis.z);
    switch (uj->type) {
      case urdf::Joint::REVOLUTE: j.type = JointType::kRevolute; break;
      case urdf::Joint::CONTINUOUS: j.type = JointType::kContinuous; break;
      case urdf::Joint::PRISMATIC: j.type = JointType::kPrismatic; break;
      case urdf::Joint::FIXED: j.type = JointType::kFixed; break;
      default: throw InputError(source + ": joint '" + xj.name + "' has an unsupported type");
    }
    if (j.type == JointType::kContinuous) {
      j.lower = -std::numeric_limits<double>::infinity();
      j.upper = std::numeric_limits<double>::infinity();
    }
    if (uj->limits) {
      if (j.type != JointType::kContinuous) {
        j.lower = uj->limits->lower;
        j.upper = uj->limits->upper;
        if (!(j.lower <= j.upper))
          throw InputError(source + " line " + std::to_string(xj.line) + ": joint '" + xj.name +
                           "' has lower limit " + std::to_string(j.lower) + " above upper limit " +
                           std::to_string(j.upper));
      }
      j.velocity = uj->limits->velocity;
      j.effort = uj->limits->effort;
    }
    if (mimic && uj->mimic) {
      j.mimic_of = xj.mimic;
      j.multiplier = uj->mimic->multiplier;
      j.offset = uj->mimic->offset;
    }
    fill_link(b, *child);
    model.AddBody(std::move(b));
    added[k] = true;
    --remaining;
    if (j.type != JointType::kFixed && !mimic) {
      coords_present.insert(xj.name);
      if (const auto w = by_master.find(xj.name); w != by_master.end())
        for (std::size_t m : w->second) ready.push(m);
    }
    if (const auto c = by_parent.find(xj.child); c != by_parent.end())
      for (std::size_t m : c->second) ready.push(m);
  }
  if (remaining > 0) throw InputError(source + ": some joints cannot be reached from the root link (cycle?)");
  std::vector<std::string> order;
  for (const XmlJoint& xj : xml_joints)
    if (xj.type != "fixed" && (!options.couple_mimic || xj.mimic.empty())) order.push_back(xj.name);
  model.SetCoordinateOrder(order);
  return model;
}

Model LoadUrdf(const std::string& path, const LoadOptions& options) {
  return ParseUrdf(ReadInputFile(path, "URDF file"), path, options);
}

std::string DefaultRobotPath() { return std::string(MOTIF_ASSET_DIR) + "/humanoid.urdf"; }

}  // namespace motif
