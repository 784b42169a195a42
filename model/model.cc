#include "model/model.h"

#include "model/error.h"

#include <cmath>
#include <limits>

namespace motif {

const char* JointTypeName(JointType type) {
  switch (type) {
    case JointType::kFixed: return "fixed";
    case JointType::kRevolute: return "revolute";
    case JointType::kContinuous: return "continuous";
    case JointType::kPrismatic: return "prismatic";
  }
  return "?";
}

const char* GeometryKindName(Geometry::Kind kind) {
  switch (kind) {
    case Geometry::Kind::kBox: return "box";
    case Geometry::Kind::kSphere: return "sphere";
    case Geometry::Kind::kCylinder: return "cylinder";
    case Geometry::Kind::kCapsule: return "capsule";
    case Geometry::Kind::kMesh: return "mesh";
  }
  return "?";
}

void Model::set_root_name(std::string name) { bodies_[0].name = std::move(name); }

Model::Model() {
  Body root;
  root.name = "world";
  bodies_.push_back(root);
  Finalize();
}

int Model::FindBody(const std::string& name) const {
  for (int i = 0; i < num_bodies(); ++i)
    if (bodies_[i].name == name) return i;
  if (name == "world") return 0;  // the root is the world, whatever the URDF calls it
  return -1;
}

int Model::BodyIndex(const std::string& name, const char* what) const {
  const int i = FindBody(name);
  if (i < 0) throw InputError(std::string("unknown ") + what + " '" + name + "' in model '" + name_ + "'");
  return i;
}

int Model::FindCoordinate(const std::string& joint_name) const {
  for (int i = 0; i < nq(); ++i)
    if (coords_[i].name == joint_name) return i;
  return -1;
}

int Model::CoordinateIndex(const std::string& joint_name) const {
  const int i = FindCoordinate(joint_name);
  if (i >= 0) return i;
  for (const Body& b : bodies_) {
    if (b.joint.name == joint_name && b.parent >= 0)
      throw InputError("joint '" + joint_name + "' has no coordinate of its own (" +
                       (b.joint.mimic_of.empty() ? std::string(JointTypeName(b.joint.type))
                                                 : "mimic of '" + b.joint.mimic_of + "'") +
                       ")");
  }
  throw InputError("unknown joint '" + joint_name + "' in model '" + name_ + "'");
}

bool Model::IsAncestor(int ancestor, int body) const {
  while (body >= 0) {
    if (body == ancestor) return true;
    body = bodies_[body].parent;
  }
  return false;
}

Eigen::VectorXd Model::lower_limits() const {
  Eigen::VectorXd v(nq());
  for (int i = 0; i < nq(); ++i) v[i] = coords_[i].lower;
  return v;
}
Eigen::VectorXd Model::upper_limits() const {
  Eigen::VectorXd v(nq());
  for (int i = 0; i < nq(); ++i) v[i] = coords_[i].upper;
  return v;
}
Eigen::VectorXd Model::velocity_limits() const {
  Eigen::VectorXd v(nq());
  for (int i = 0; i < nq(); ++i) v[i] = coords_[i].velocity;
  return v;
}

double Model::RobotMass() const {
  double m = 0.0;
  for (const Body& b : bodies_)
    if (!b.is_object) m += b.inertial.mass;
  return m;
}

int Model::AddBody(Body body) {
  if (body.name.empty()) throw InputError("a body needs a name");
  if (FindBody(body.name) >= 0) throw InputError("duplicate body name '" + body.name + "'");
  if (body.parent < 0 || body.parent >= num_bodies())
    throw InputError("body '" + body.name + "': parent index " + std::to_string(body.parent) + " out of range");
  Joint& j = body.joint;
  if (j.moving()) {
    if (j.axis.norm() < 1e-12) throw InputError("joint '" + j.name + "': zero axis");
    j.axis.normalize();
    if (j.mimic_of.empty()) {
      j.q_index = nq();
      j.multiplier = 1.0;
      j.offset = 0.0;
      Coordinate c;
      c.name = j.name;
      c.body = num_bodies();
      c.type = j.type;
      c.lower = j.lower;
      c.upper = j.upper;
      c.velocity = j.velocity;
      coords_.push_back(c);
    } else {
      const int master = FindCoordinate(j.mimic_of);
      if (master < 0)
        throw InputError("joint '" + j.name + "' mimics '" + j.mimic_of + "', which is not a moving joint");
      j.q_index = master;
    }
  } else {
    j.q_index = -1;
  }
  bodies_.push_back(std::move(body));
  Finalize();
  return num_bodies() - 1;
}

void Model::Reparent(int body, int new_parent, const Iso3& X_PB) {
  if (body <= 0 || body >= num_bodies()) throw InputError("reparent: body index out of range");
  if (new_parent < 0 || new_parent >= num_bodies()) throw InputError("reparent: parent index out of range");
  Body& b = bodies_[body];
  if (b.joint.moving())
    throw InputError("cannot re-hang body '" + b.name + "': its joint '" + b.joint.name + "' is not fixed");
  if (IsAncestor(body, new_parent))
    throw InputError("cannot re-hang body '" + b.name + "' under '" + bodies_[new_parent].name +
                     "': that body is in its own subtree (cycle)");
  b.parent = new_parent;
  b.joint.X_PJ = X_PB;
  Finalize();
}

void Model::SetCoordinateOrder(const std::vector<std::string>& names) {
  if (static_cast<int>(names.size()) != nq())
    throw InputError("coordinate order: expected " + std::to_string(nq()) + " names, got " +
                     std::to_string(names.size()));
  std::vector<int> new_index(nq(), -1);
  std::vector<Coordinate> coords(nq());
  for (int k = 0; k < nq(); ++k) {
    const int old = FindCoordinate(names[k]);
    if (old < 0 || new_index[old] >= 0) throw InputError("coordinate order: bad or repeated joint '" + names[k] + "'");
    new_index[old] = k;
    coords[k] = coords_[old];
  }
  for (Body& b : bodies_)
    if (b.joint.q_index >= 0) b.joint.q_index = new_index[b.joint.q_index];
  coords_ = std::move(coords);
}

void Model::Finalize() {
  const int n = num_bodies();
  children_.assign(n, {});
  for (int i = 1; i < n; ++i) children_[bodies_[i].parent].push_back(i);
  order_.clear();
  order_.reserve(n);
  depth_.assign(n, 0);
  // Depth-first from the root: parents before children.
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    order_.push_back(i);
    const auto& ch = children_[i];
    for (auto it = ch.rbegin(); it != ch.rend(); ++it) {
      depth_[*it] = depth_[i] + 1;
      stack.push_back(*it);
    }
  }
  support_.assign(n, {});
  for (int i : order_) {
    if (i == 0) continue;
    support_[i] = support_[bodies_[i].parent];
    if (bodies_[i].joint.moving()) support_[i].push_back(i);
  }
}

}  // namespace motif
