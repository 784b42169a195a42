#pragma once
/// Kinematic tree of a robot and the objects of its scene.
///
/// A Model is a tree of bodies. Body 0 is the root (the world frame, identity). Every other
/// body hangs from its parent through exactly one joint (revolute, continuous, prismatic or
/// fixed; a planar or floating base is a chain of such joints through massless bodies).
/// Scene objects (table, cylinders, tray, obstacles) are bodies of the same tree, hanging from
/// the world or from another object through a fixed joint.
///
/// Coordinates q (size nq): one per non-fixed, non-mimic joint, in the order the joints appear
/// in the URDF document. A mimic joint moves by multiplier·q[master] + offset and adds its
/// motion to its master's Jacobian column (LoadOptions::couple_mimic = false treats mimic
/// joints as independent coordinates instead, as Orocos KDL does).
///
/// The Model describes; every computed quantity lives in Data (kinematics.h). Body-schema changes
/// (Reparent) are explicit operations on the Model, after which a Data must be rebuilt
/// (Data::Data(model)) or refreshed (ForwardKinematics).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

namespace motif {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Iso3 = Eigen::Isometry3d;

enum class JointType { kFixed, kRevolute, kContinuous, kPrismatic };
const char* JointTypeName(JointType type);

/// A collision primitive attached to a body. Sizes in metres:
/// box: full extents (x, y, z); sphere: radius = size.x(); cylinder and capsule: radius =
/// size.x(), length of the straight part along the local z axis = size.y(); mesh: `mesh`
/// path, scaled by `size`.
struct Geometry {
  enum class Kind { kBox, kSphere, kCylinder, kCapsule, kMesh };
  Kind kind = Kind::kSphere;
  Vec3 size = Vec3::Zero();
  std::string mesh;
  Iso3 X_BG = Iso3::Identity();  ///< pose of the geometry in its body's frame
};
const char* GeometryKindName(Geometry::Kind kind);

struct Inertial {
  double mass = 0.0;
  Vec3 com = Vec3::Zero();            ///< centre of mass in the body frame
  Mat3 inertia = Mat3::Zero();        ///< about the COM, in the body frame axes
};

/// The joint through which a body hangs from its parent.
struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  Iso3 X_PJ = Iso3::Identity();       ///< joint frame in the parent body frame (URDF origin)
  Vec3 axis = Vec3::UnitZ();          ///< unit axis in the joint frame
  int q_index = -1;                   ///< coordinate that drives it; -1 for fixed
  double multiplier = 1.0;            ///< joint value = multiplier * q[q_index] + offset
  double offset = 0.0;
  std::string mimic_of;               ///< master joint name of a mimic joint, else empty
  double lower = 0.0, upper = 0.0;    ///< position limits (continuous: ±inf)
  double velocity = 0.0;              ///< velocity limit (0: none given)
  double effort = 0.0;
  bool moving() const { return type != JointType::kFixed; }
};

struct Body {
  std::string name;
  int parent = -1;                    ///< parent body index; -1 only for the root
  Joint joint;
  Inertial inertial;
  std::vector<Geometry> collisions;
  bool is_object = false;             ///< a scene object (not part of the robot)
  double saliency = 0.0;              ///< for the attention list (objects)
  std::optional<Iso3> X_BGrasp;       ///< grasp frame in the body frame (objects)
};

/// Coordinate metadata, index = position in q.
struct Coordinate {
  std::string name;                   ///< name of the joint that owns it
  int body = -1;                      ///< body whose joint it is
  JointType type = JointType::kFixed;
  double lower = 0.0, upper = 0.0, velocity = 0.0;
};

class Model {
 public:
  Model();  ///< just the root body "world"

  int num_bodies() const { return static_cast<int>(bodies_.size()); }
  int nq() const { return static_cast<int>(coords_.size()); }
  const std::string& name() const { return name_; }
  void set_name(std::string name) { name_ = std::move(name); }
  /// Renames the root body (loaders: the URDF root link). "world" always finds the root too.
  void set_root_name(std::string name);

  const Body& body(int index) const { return bodies_[index]; }
  const std::vector<Body>& bodies() const { return bodies_; }
  const Coordinate& coordinate(int index) const { return coords_[index]; }
  const std::vector<Coordinate>& coordinates() const { return coords_; }

  /// Body index by name, or -1.
  int FindBody(const std::string& name) const;
  /// Body index by name; throws InputError naming `name` (and `what`, e.g. "link") if absent.
  int BodyIndex(const std::string& name, const char* what = "body") const;
  /// Coordinate index of a joint by joint name, or -1 (fixed, mimic or unknown joints).
  int FindCoordinate(const std::string& joint_name) const;
  /// Coordinate index; throws InputError if the joint is unknown or has no coordinate.
  int CoordinateIndex(const std::string& joint_name) const;

  /// Bodies in an order where every parent precedes its children (root first).
  const std::vector<int>& order() const { return order_; }
  /// Bodies with a moving joint on the path root → body (inclusive), root side first.
  const std::vector<int>& support(int body) const { return support_[body]; }
  /// True if `ancestor` is on the path root → body (a body is its own ancestor).
  bool IsAncestor(int ancestor, int body) const;
  /// Children of a body.
  const std::vector<int>& children(int body) const { return children_[body]; }

  Eigen::VectorXd lower_limits() const;
  Eigen::VectorXd upper_limits() const;
  Eigen::VectorXd velocity_limits() const;
  /// Total mass of the robot bodies (objects excluded unless attached to the robot).
  double RobotMass() const;

  /// Adds a body (fixed joint or moving joint; a moving one gets the next coordinate unless
  /// it is a mimic joint). Returns its index. Throws InputError on a duplicate name, an
  /// unknown parent or an invalid joint.
  int AddBody(Body body);

  /// Body schema: re-hangs `body` (with its subtree) under `new_parent` through a fixed joint
  /// with origin X_PB (pose of the body in the new parent's frame). The body's previous joint
  /// must be fixed. Throws InputError if that would create a cycle.
  void Reparent(int body, int new_parent, const Iso3& X_PB);

  /// Renumbers the coordinates so that coordinate i is the joint named names[i]; `names`
  /// must be a permutation of the current coordinate names. Used by loaders to restore
  /// document order after adding bodies in tree order.
  void SetCoordinateOrder(const std::vector<std::string>& names);

  /// Mutable access for loaders (e.g. saliency updates); structure changes go through
  /// AddBody/Reparent.
  Body& mutable_body(int index) { return bodies_[index]; }

 private:
  void Finalize();

  std::string name_;
  std::vector<Body> bodies_;
  std::vector<Coordinate> coords_;
  std::vector<int> order_;
  std::vector<std::vector<int>> support_;
  std::vector<std::vector<int>> children_;
  std::vector<int> depth_;
};

struct LoadOptions {
  bool couple_mimic = true;  ///< false: a mimic joint gets its own coordinate (KDL convention)
  /// Directory that `package://<pkg>/` mesh paths resolve to; empty: the URDF's directory.
  std::string package_dir;
};

/// Loads a URDF file. Throws InputError naming the file for a missing file, malformed XML,
/// a revolute/prismatic joint without limits, a cycle or an unknown link.
Model LoadUrdf(const std::string& path, const LoadOptions& options = {});
/// Same from XML text; `source` names it in error messages.
Model ParseUrdf(const std::string& xml, const std::string& source, const LoadOptions& options = {});

/// Path of the bundled humanoid URDF.
std::string DefaultRobotPath();

}  // namespace motif
