// URDF → Model. urdfdom parses the links and joints; tinyxml2 gives what urdfdom does not:
// the document order of the joints (urdfdom keeps them in a std::map) and precise messages
// for the common mistakes, with line numbers.
#include "model/error.h"
#include "model/model.h"

#include <tinyxml2.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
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
  for (auto* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    const char* n = l->Attribute("name");
    if (!n) throw InputError(source + ": <link> without a name at line " + std::to_string(l->GetLineNum()));
    if (!links.insert(n).second)
      throw InputError(source + ": duplicate link '" + std::string(n) + "' at line " + std::to_string(l->GetLineNum()));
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
    if (auto* m = j->FirstChildElement("mimic"); m && m->Attribute("joint")) xj.mimic = m->Attribute("joint");
    if (parent_of.count(xj.child))
      throw InputError(where + ": link '" + xj.child + "' has two parents ('" + parent_of[xj.child] + "' and '" +
                       xj.parent + "')");
    parent_of[xj.child] = xj.parent;
    joints.push_back(xj);
  }
  // Cycle check: walk up from every link.
  for (const auto& [child, parent] : parent_of) {
    std::set<std::string> seen{child};
    std::string cur = parent;
    while (parent_of.count(cur)) {
      if (!seen.insert(cur).second)
        throw InputError(source + ": the joints form a cycle through link '" + cur + "'");
      cur = parent_of[cur];
    }
    if (cur == child) throw InputError(source + ": the joints form a cycle through link '" + child + "'");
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
          g.size = Vec3(m->scale.x, m->scale.y, m->scale.z);
          break;
        }
        default: continue;
      }
      b.collisions.push_back(g);
    }
  };
  fill_link(model.mutable_body(0), *urdf->getRoot());

  // Add bodies parent-first, choosing the earliest joint in the document whose parent (and
  // mimic master, when coupled) is present; then renumber the coordinates in document order.
  std::vector<bool> added(xml_joints.size(), false);
  std::set<std::string> present{urdf->getRoot()->name};
  std::set<std::string> coords_present;
  std::size_t remaining = xml_joints.size();
  while (remaining > 0) {
    bool progress = false;
    for (std::size_t k = 0; k < xml_joints.size(); ++k) {
      if (added[k]) continue;
      const XmlJoint& xj = xml_joints[k];
      if (!present.count(xj.parent)) continue;
      const bool mimic = options.couple_mimic && !xj.mimic.empty();
      if (mimic && !coords_present.count(xj.mimic)) {
        bool master_exists = false;
        for (const auto& o : xml_joints) master_exists |= (o.name == xj.mimic && o.type != "fixed");
        if (!master_exists)
          throw InputError(source + " line " + std::to_string(xj.line) + ": joint '" + xj.name + "' mimics '" +
                           xj.mimic + "', which is not a moving joint of this robot");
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
      if (j.type != JointType::kFixed && !mimic) coords_present.insert(xj.name);
      present.insert(xj.child);
      added[k] = true;
      --remaining;
      progress = true;
      break;  // restart from the earliest joint in the document
    }
    if (!progress) throw InputError(source + ": some joints cannot be reached from the root link (cycle?)");
  }
  std::vector<std::string> order;
  for (const XmlJoint& xj : xml_joints)
    if (xj.type != "fixed" && (!options.couple_mimic || xj.mimic.empty())) order.push_back(xj.name);
  model.SetCoordinateOrder(order);
  return model;
}

Model LoadUrdf(const std::string& path, const LoadOptions& options) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open URDF file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseUrdf(ss.str(), path, options);
}

std::string DefaultRobotPath() { return std::string(MOTIF_ASSET_DIR) + "/humanoid.urdf"; }

}  // namespace motif
