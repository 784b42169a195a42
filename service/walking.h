#pragma once
/// Walking to the table (paper §VI: "the robot ... walks to the table"; issue 15): what the
/// state chart's approach node needs to move a planar mobile base before it reaches, and the
/// experiments' `--start-distance`.
///
/// - Planar base: the robot description's "base_joints" (solver/movement/robot_description.h)
///   that translate the base along the world's x and y axes (prismatic, axis ±x / ±y in the
///   world) and turn it about the vertical (revolute, axis ±z). A description without base
///   joints (Baxter, Unitree H1) has none, and the robot never walks. The robot faces along
///   its base body's +x axis (the base body: the child of the last base joint; without a base,
///   the root's +x, the world's x).
/// - Reach at the start (ProbeReach): for each (object, hand) pair a whole-body IK reach of the
///   hand's grasp frame position onto the object's grasp-frame position (the object's origin if
///   it has no grasp frame), from the start posture with the base joints and the locked joints
///   held, kProbeDuration long (via-point at kProbeViaTime); the object is out of reach when the
///   reach ends farther than a tolerance from it.
/// - Stance (PlanStance): in front of the linked objects, with m their horizontal middle: when
///   m lies within kMaxStanceBearing of the base's heading, the base walks straight on along
///   its heading until m is `standoff` ahead (measured along the heading; the side offset is
///   kept, as in the shipped scenes, whose objects lie 0.42–0.44 m ahead of the robot);
///   otherwise it turns to face m and stands `standoff` from it. The walk (WalkController) is a whole-body IK
///   with one task, the base joints, on a minimum-jerk path from where the base is to the stance
///   (at `speed` m/s and `turn_rate` rad/s on average, at least 0.5 s), then held there for
///   `settle`; the other joints keep their posture (only the null space moves them).
/// - `--start-distance M` (MoveRobotBack): the robot stands M metres further back from the
///   table: the scene's base placement (its "q0" of the base joints) moves M back along the
///   robot's facing direction at that placement; for a robot without a planar base the scene's
///   objects (those hanging from the world) move M away along the robot's facing direction
///   instead, which is the same relative placement.
#include "model/model.h"
#include "model/scene.h"
#include "solver/controller.h"

#include <Eigen/Core>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace motif {

struct MovementRequest;

inline constexpr double kProbeDuration = 2.0;  ///< s, the start-reach probe's length
inline constexpr double kProbeViaTime = 1.5;   ///< s, the time of its via-point
inline constexpr double kMaxStanceBearing = 0.5236;  ///< rad (30°): objects within it of the heading: walk straight on

/// The coordinates of a planar base (−1: none) and its body.
struct PlanarBase {
  int x = -1, y = -1, yaw = -1;
  double sx = 1, sy = 1, syaw = 1;  ///< the joint axis' sign against world x, y, z
  int body = -1;                    ///< the base body (child of the last base joint)
  std::vector<int> coordinates;     ///< every base joint's coordinate (held when not walking)
  bool can_walk() const { return x >= 0 && y >= 0 && yaw >= 0 && body > 0; }
};

/// The planar base of `base_joints` (names of the description) on `model`. Joints that are
/// not x, y or yaw of a planar base leave it unable to walk (`why` says which, if given).
/// InputError for a name the model does not have.
PlanarBase FindPlanarBase(const Model& model, const std::vector<std::string>& base_joints, std::string* why = nullptr);

/// (x, y, yaw) of the base body in the world at q (without a walking base: the root's, 0).
Eigen::Vector3d BasePose(const Model& model, const PlanarBase& base, const Eigen::VectorXd& q);

/// One start-reach probe's result.
struct ReachProbe {
  int object = 0, hand = 0;
  double error_m = 0.0;   ///< distance left at the probe's end
  bool in_reach = true;
};
/// The probes of the (object, hand) pairs from q with the coordinates in `held` and those
/// whose `weights` entry is ≥ 1e6 (locked) held; `weights` empty: 1. Objects without a grasp
/// frame are probed at their origin.
std::vector<ReachProbe> ProbeReach(const Model& model, const Eigen::VectorXd& q, const std::vector<std::pair<int, int>>& object_hand,
                                   const std::vector<int>& held, const Eigen::VectorXd& weights, double tolerance,
                                   double dt = 0.01);

struct WalkPlan {
  Eigen::Vector3d from = Eigen::Vector3d::Zero(), to = Eigen::Vector3d::Zero();  ///< base (x, y, yaw)
  Eigen::Vector3d q_from = Eigen::Vector3d::Zero(), q_to = Eigen::Vector3d::Zero();  ///< joint values (x, y, yaw)
  double distance = 0.0;  ///< m, straight line
  double turn = 0.0;      ///< rad
  double walk_time = 0.0; ///< s, the minimum-jerk path
  double duration = 0.0;  ///< s, walk_time + settle
};
/// The stance in front of `targets` (world points, their horizontal middle m) for the base at q.
WalkPlan PlanStance(const Model& model, const PlanarBase& base, const Eigen::VectorXd& q, const std::vector<Vec3>& targets,
                    double standoff, double speed, double turn_rate, double settle);

/// The walk's controller from (q, q̇): task "base" (the base joints) along the plan's
/// minimum-jerk path (a via-point every 0.1 s), then held at the stance; joint limits (without
/// `unlimited`) in the null space. `options` as the execution's controllers.
std::unique_ptr<Controller> WalkController(const Model& model, const PlanarBase& base, const WalkPlan& plan,
                                           const Eigen::VectorXd& q, const Eigen::VectorXd& qdot,
                                           const ControllerOptions& options, const std::vector<int>& unlimited);

/// `--start-distance`: the request's scene with the robot `distance` m further back (header).
/// InputError for a distance < 0 or not finite, or a base joint pushed outside its limits.
void MoveRobotBack(MovementRequest& request, double distance);

/// Why the request cannot start, before anything is built: an object out of reach at the
/// start (the probes above for L1 with the request's hand and L2 with the hand the request
/// attaches it to, else L1's hand) on a robot without a planar base, named with the distance
/// left and why the robot cannot walk; empty when the robot can walk or everything is in reach.
/// (The movement layer's own preparatory reach would otherwise reject such a request as
/// invalid input.) InputError as BuildSession for unknown names.
std::string OutOfReachWithoutBase(const MovementRequest& request, double tolerance);

}  // namespace motif
