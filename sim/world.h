#pragma once
/// The physical world of the experiments: the robot and its scene in Bullet (double precision).
///
/// A World is built from a Model (robot bodies and scene-object bodies, model/model.h), the
/// Scene it came from (roles: "object", "obstacle", "table") and a start configuration q:
///
/// - The robot is one btMultiBody with a fixed base at the model's root (the world frame W).
///   Every robot body is a Bullet link, parents first; its joint becomes a revolute,
///   prismatic or fixed Bullet joint (a planar base is the chain of prismatic/revolute joints
///   the URDF gives). Bullet's link frame L of body B sits at B's centre of mass with the
///   principal axes of B's inertia (identity when the inertia is diagonal in B):
///   X_BL = (R_BL, c_B). Mass, inertia and collision shapes come from the URDF.
/// - Bodies with (almost) no mass (< 1e-6 kg: the virtual planar-base links, grasp and camera
///   frames) get WorldOptions::virtual_mass (default 0.01 kg) and an isotropic inertia of
///   virtual_inertia (default 1e-5 kg m²), so the articulated-body algorithm stays regular.
///   Their effect on the robot (≈ 49 kg) is below 0.1 %.
/// - Every robot link has a collider (Bullet puts servos and limits into the simulation island
///   of their link's collider and drops them for links without one); links without shapes get
///   a 1 mm sphere that collides with nothing.
/// - Every joint with limits has a btMultiBodyJointLimitConstraint (active near the limits:
///   WorldOptions::limit_band, or torque_limit_band under kTorque). Every moving joint is servoed to its target (SetTargets; mimic
///   joints to multiplier·q_master + offset), by one of two actuations (WorldOptions::actuation):
///   - kTorque (default): explicit joint torques, no constraint rows. Each physics step, from the
///     measured joint state (q_b, q̇_b of every joint b) and the targets (q*_b, q̇*_b):
///       q̈*_b = ω² (q*_b − q_b) + 2ζω (q̇*_b − q̇_b)        (ω = servo_frequency, ζ = servo_damping)
///       τ = InverseDynamics(q, q̇, q̈*)  (model/dynamics.h: M(q) q̈* + C q̇ + G(q), with the
///           objects the Model's body schema hangs below the hands as their load, and the same
///           virtual masses as Bullet's links),
///       τ_b clamped to ±effort_b (URDF; 1000 when the URDF gives none), applied with
///       btMultiBody::addJointTorque.
///     Unsaturated and with a matching model, every joint then follows a critically damped
///     second-order response of natural frequency ω to its target.
///   - kServo: a btMultiBodyJointMotor per joint (one constraint row each, one articulated-body
///     pass per row per step: the costlier peer of kTorque), velocity command
///     v* = q̇* + servo_gain·(q* − q)/time_step, impulse per step bounded by effort × time step.
/// - Every scene object is a btRigidBody (mass from the scene, inertia of its first shape),
///   standing where the configuration puts it, dynamic but for the table (static_table);
///   objects at rest sleep (WorldOptions::sleeping). A static floor plane lies at z = 0, or
///   at the lowest frame of a role "table" object below that (a table's frame is where it
///   stands: a robot whose root is above its ground, as Baxter's base or H1's pelvis, has it
///   below z = 0).
/// - Shapes: box, sphere, cylinder, capsule as Bullet primitives, STL meshes as the convex hull
///   of their vertices (other mesh formats are left out and listed by skipped_shapes()). The
///   collision margin is 1 mm (Bullet's default of 4 cm would round the 1 cm fingers).
/// - Contact: friction 0.8, restitution 0 for every body unless WorldOptions says otherwise;
///   rolling and spinning friction 0.01 on the objects. Gravity (0, 0, −9.81) m/s². Fixed
///   step 1 ms (Step() advances exactly one time_step); 20 solver iterations. The robot does
///   not collide with itself (the controller keeps its links
///   apart kinematically) nor with the floor (it stands on its planar base, and its arms do
///   not reach down there); it collides with every object.
///
/// Grasp(object, hand) adds a fixed constraint between the hand's link and the object at their
/// current relative pose; Release removes it. Callers keep the Model's body schema in step
/// (Attach/Detach, model/body_schema.h) at the same instant — sim/execute does.
///
/// Contacts are reported between named bodies ("left_finger_a", "cup_red", "floor"): a pair is
/// in contact while a manifold point is closer than contact_distance (1 mm); it begins at the
/// first such step and ends after end_delay (10 ms) without one (debounce against resting
/// jitter); the end time is that of the first step without contact.
///
/// Headless; deterministic: the same inputs give bit-identical trajectories.
#include "model/model.h"
#include "model/scene.h"

#include <Eigen/Core>

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace motif::sim {

struct WorldOptions {
  double time_step = 0.001;                  ///< s
  Vec3 gravity{0.0, 0.0, -9.81};             ///< m/s²
  double friction = 0.8;
  double restitution = 0.0;
  /// Rolling and spinning friction of the objects (Bullet's coefficients; 0 lets a cylinder
  /// lying on the table roll away from any nudge, as no real cup does).
  double rolling_friction = 0.01;
  double virtual_mass = 0.01;                ///< kg, for bodies without mass
  double virtual_inertia = 1e-5;             ///< kg m², isotropic, for bodies without mass
  double collision_margin = 0.001;           ///< m
  /// Joint actuation (header): explicit computed torques or Bullet's joint motors.
  enum class Actuation { kTorque, kServo };
  Actuation actuation = Actuation::kTorque;
  double servo_frequency = 40.0;             ///< rad/s: ω of kTorque (ω·time_step ≪ 1)
  double servo_damping = 1.0;                ///< ζ of kTorque
  /// kServo: velocity command v* = v_cmd + servo_gain·(q_cmd − q)/time_step, bounded by the effort.
  double servo_gain = 0.1;
  int solver_iterations = 20;
  /// A joint's limit constraint takes part while the joint is closer than this to a limit
  /// (rad or m; at most a quarter of its range): far from its limits a joint cannot reach
  /// them within one step, and each constraint row costs an articulated-body pass.
  double limit_band = 0.05;
  /// kTorque: the band instead of limit_band, on the joint value or its value two steps ahead
  /// at the current rate; the torque servo's targets are kept 2 × torque_limit_band inside the
  /// limits, so a joint held at a limit (a closed gripper) does not keep its limit rows.
  double torque_limit_band = 1e-4;
  /// Objects at rest sleep (Bullet's deactivation: slower than sleep_linear m/s and
  /// sleep_angular rad/s for 2 s): a sleeping island of objects on the table costs no contact
  /// solving. Contact with anything awake, Grasp, Release and MoveObject wake them.
  bool sleeping = true;
  /// Bodies with the scene role "table" are static (fixed to the floor): the paper's table does
  /// not move, and a dynamic one would tie every object on it into one island with the robot
  /// (Bullet unites islands by overlapping bounding boxes) that could never sleep.
  bool static_table = true;
  double sleep_linear = 0.01, sleep_angular = 0.05;
  double contact_distance = 0.001;           ///< m: closer is "in contact"
  double end_delay = 0.010;                  ///< s without contact before a contact ends
  bool floor = true;
};

/// What a collision body is, for contact kinds and queries.
enum class Role { kRobot, kObject, kObstacle, kTable, kFloor };
const char* RoleName(Role role);

struct ContactEvent {
  double time = 0.0;
  bool begin = true;
  std::string a, b;   ///< body names, robot body first, then by role (object, obstacle, table, floor)
  std::string kind;   ///< "<role a>-<role b>", e.g. "robot-object", "object-table", "robot-obstacle"
};

class World {
 public:
  /// Builds the world at configuration q (size nq, inside the limits; InputError otherwise)
  /// with the objects where the Model puts them at q. Objects carried by the robot in the
  /// Model (hanging below a robot body) are grasped in physics too. Throws InputError for a
  /// scene object missing in the model or a non-finite option.
  World(const Model& model, const Scene& scene, const Eigen::Ref<const Eigen::VectorXd>& q,
        const WorldOptions& options = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const Model& model() const { return *model_; }
  const WorldOptions& options() const { return options_; }
  double time() const { return time_; }
  long long steps() const { return steps_; }

  /// Servo targets: joint positions (nq) and velocities (nq, or empty for zero). Mimic joints
  /// follow their master. Throws InputError on a wrong size or NaN.
  void SetTargets(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qdot);
  void SetTargets(const Eigen::Ref<const Eigen::VectorXd>& q) { SetTargets(q, Eigen::VectorXd()); }
  /// Sets one coordinate's servo target alone (e.g. a gripper) without touching the others.
  void SetTarget(int coordinate, double q, double qdot = 0.0);
  const Eigen::VectorXd& target_positions() const { return q_target_; }

  /// Advances the world by n fixed steps and updates contacts and events. Under kTorque the
  /// Model's body schema must match the grasps at every step (Attach with Grasp, Detach with
  /// Release): it says which objects load which joints.
  void Step(int n = 1);

  // ---- state out
  /// Measured joint positions and velocities (nq; masters of mimic joints).
  Eigen::VectorXd JointPositions() const;
  Eigen::VectorXd JointVelocities() const;
  /// Pose in the world of a model body's frame: robot link (from Bullet's link transform) or
  /// scene object. Throws InputError for a body that is neither (e.g. the root).
  Iso3 BodyPose(int body) const;
  /// Object bodies of the model, in model order.
  const std::vector<int>& objects() const { return object_bodies_; }
  Role role(int body) const;
  /// Linear velocity of an object's frame origin (m/s).
  Vec3 ObjectVelocity(int body) const;
  /// Sets an object's pose (and zero velocity): a perturbation by the experimenter.
  void MoveObject(int body, const Iso3& X_WO);

  // ---- grasp
  /// Fixed constraint between robot body `hand` and object `object` at their current relative
  /// pose. Throws InputError if `object` is not an object, `hand` not a robot body, or the
  /// object is already grasped.
  void Grasp(int object, int hand);
  /// Removes the object's grasp constraint (no-op if it has none).
  void Release(int object);
  bool IsGrasped(int object) const;
  /// Robot body holding `object`, or -1.
  int GraspingBody(int object) const;
  /// Switches contacts between a robot body and an object off (or on again). Used for the
  /// palm and fingers of a hand with the object it grasps: the bundled hand's grasp frame
  /// puts the palm 5 mm into a 7 cm cup; the grasp itself is the fixed constraint.
  void IgnoreContacts(int robot_body, int object, bool ignore = true);

  // ---- contacts and queries
  /// Pairs in contact now (body indices; -1 is the floor).
  std::vector<std::pair<int, int>> Contacts() const;
  /// Every begin/end event so far, in time order; events_since(n) the ones after the first n.
  const std::vector<ContactEvent>& events() const { return events_; }
  /// Signed distance between two bodies (robot bodies or objects) over all their shapes, by
  /// Bullet's GJK/EPA closest-point query (negative: penetration depth). +inf if either has
  /// no shapes.
  double Distance(int body_a, int body_b) const;
  /// The first body a straight ray from `from` to `to` (world, m) hits, by Bullet's ray test
  /// against every collider (robot links, objects, table, floor; the 1 mm placeholders of
  /// links without shapes are not hit), skipping the bodies in `ignore` (e.g. the camera's own
  /// head). Returns the body index (-1: the floor) and sets *fraction to the hit's fraction of
  /// the ray, or returns kNoHit. Throws InputError for a non-finite point.
  static constexpr int kNoHit = -2;
  int RayTest(const Vec3& from, const Vec3& to, const std::vector<int>& ignore = {}, double* fraction = nullptr) const;
  /// Joint torques (N m or N) of the last step under kTorque, per coordinate (masters only;
  /// zero before the first step and under kServo).
  Eigen::VectorXd JointTorques() const;
  /// Shapes left out (non-STL meshes), one line each.
  const std::vector<std::string>& skipped_shapes() const { return skipped_; }
  /// Name of a body index (-1: "floor").
  std::string BodyName(int body) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const Model* model_;
  WorldOptions options_;
  double time_ = 0.0;
  long long steps_ = 0;
  Eigen::VectorXd q_target_, qdot_target_;
  std::vector<int> object_bodies_;
  std::vector<ContactEvent> events_;
  std::vector<std::string> skipped_;
  void UpdateContacts();
  void ApplyTorques();
};

}  // namespace motif::sim
