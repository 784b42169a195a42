#pragma once
/// Pair rules of the collision model: which bodies are checked against which.
///
/// Roles of bodies (AssignRoles):
///   robot       a body with is_object == false (the root too, if it has shapes);
///   environment an object (is_object) whose ancestors are objects or the root;
///   attached    an object hanging below a robot body (after Model::Reparent under a hand):
///               it counts as part of the robot.
///
/// Pairs (CollisionPair, body_a always on the robot side):
///   kSelf        robot/attached vs robot/attached, except
///                - rigidly connected bodies (no moving joint between them; e.g. a tray and
///                  its cups, a carried object and its hand),
///                - bodies at most `min_joint_separation` joint groups apart (see
///                  JointSeparation: consecutive moving joints joined only by bodies without
///                  shapes, like a 3-DOF wrist, count once, and so do a mimic joint and its
///                  master; so with the default 1 a hand is never paired with its fingers or
///                  its forearm, the fingers of a gripper not with each other, and an object
///                  carried by that hand with none of them),
///                - pairs closer than `reference_clearance` at the reference configuration
///                  (robot–robot) or at the configuration given to UpdatePairs (pairs with an
///                  attached object: e.g. the second hand of a bimanual grasp);
///   kEnvironment robot/attached vs environment (a carried object vs the table, an obstacle).
///   Environment vs environment is never paired (a cup standing on a tray, the tray on the
///   table). Then `include` adds pairs and `exclude` removes pairs, by body name.
///
/// The distance test at a reference configuration needs distance queries; it is done by
/// CollisionModel::UpdatePairs (collision.h) on the candidates built here.
#include "model/collision_shapes.h"
#include "model/model.h"

#include <Eigen/Core>

#include <string>
#include <utility>
#include <vector>

namespace motif {

struct CollisionOptions {
  /// Self pairs at most this many joint groups apart are excluded (0: only rigidly connected
  /// bodies are excluded). Also applies between an attached object and the robot, measured
  /// from the carrying body.
  int min_joint_separation = 1;
  /// Self pairs whose distance is at most this at the reference configuration are excluded
  /// (0: only overlapping ones). Negative: no exclusion by distance.
  double reference_clearance = 0.0;
  /// Configuration for the exclusion test of robot–robot pairs; empty: q = 0 clamped into
  /// the joint limits.
  Eigen::VectorXd reference_q;
  /// Body-name pairs always checked (whatever the rules above say), and never checked (applied
  /// last). "*" matches every body with shapes: {"head", "*"} in exclude removes every pair
  /// of the head.
  std::vector<std::pair<std::string, std::string>> include;
  std::vector<std::pair<std::string, std::string>> exclude;
  /// libccd GJK: stop when the distance improves by less than this [m]. It bounds the error of
  /// distances of curved shapes, and (roughly as its square root) that of their nearest points
  /// and normals: 1e-9 leaves gradient errors of ~1e-4 relative for cylinder pairs, 1e-12 ~5e-6.
  /// Cost: a cylinder pair takes ~1.6–2× longer at 1e-12 than at 1e-6 (box and sphere pairs
  /// are unaffected).
  double gjk_tolerance = 1e-12;
  int gjk_max_iterations = 1000;
  PenetrationMethod penetration = PenetrationMethod::kEpa;
  double epa_tolerance = 1e-6;  ///< EPA: stop when the depth bounds are this close [m]

  NarrowPhaseOptions narrow_phase() const {
    return {gjk_tolerance, gjk_max_iterations, penetration, epa_tolerance};
  }
};

enum class PairKind { kSelf, kEnvironment };
const char* PairKindName(PairKind kind);

enum class BodyRole { kNone, kRobot, kEnvironment, kAttached };
const char* BodyRoleName(BodyRole role);

struct CollisionPair {
  int body_a = -1;                    ///< robot or attached body
  int body_b = -1;                    ///< robot, attached or environment body
  PairKind kind = PairKind::kSelf;
  bool attached = false;              ///< at least one of the bodies is an attached object
  int first_shape_pair = 0;           ///< range [first, first + num) in shape_pairs()
  int num_shape_pairs = 0;
};

struct ShapePair {
  int shape_a = -1;                   ///< index into shapes(), on body_a of its pair
  int shape_b = -1;
  int pair = -1;                      ///< index into pairs()
};

/// Selects pairs by kind and by body names. A pair passes if its kind is enabled, and (if
/// `bodies` is not empty) one of its bodies is named there, and (if `others` is not empty)
/// the other body is named in `others`. E.g. {bodies = {"cup"}, others = {"obstacle"}} keeps
/// just the carried cup vs the obstacle.
struct PairFilter {
  bool self = true;
  bool environment = true;
  bool attached_only = false;         ///< keep only pairs with an attached object
  std::vector<std::string> bodies;
  std::vector<std::string> others;
};

/// The role of every body of `model` (size num_bodies), from is_object and the tree.
std::vector<BodyRole> AssignRoles(const Model& model);

/// Number of joint groups between two bodies: moving joints on the tree path, where a run
/// of moving joints connected only through bodies without shapes counts as one, and groups
/// driven by a common coordinate (a mimic joint and its master: the two fingers of a
/// parallel gripper) count once. 0 means rigidly connected. Throws InputError for an index
/// out of range.
int JointSeparation(const Model& model, const ShapeSet& shapes, int body_a, int body_b);

/// A pair that passed the rules; `test` says whether its distance must still be checked
/// against reference_clearance: 0 no, 1 at the reference configuration, 2 at the
/// configuration of the body-schema change.
struct PairCandidate {
  CollisionPair pair;
  int test = 0;
};

/// The pairs allowed by the rules above (all but the distance test), in body order.
/// Throws InputError for unknown body names in include/exclude.
std::vector<PairCandidate> CandidatePairs(const Model& model, const ShapeSet& shapes,
                                          const std::vector<BodyRole>& roles, const CollisionOptions& options,
                                          bool have_q_attached);

/// Writes the pair and shape-pair lists of `candidates` (every shape of body_a against every
/// shape of body_b), replacing their contents.
void FillPairs(const ShapeSet& shapes, const std::vector<PairCandidate>& candidates,
               std::vector<CollisionPair>& pairs, std::vector<ShapePair>& shape_pairs);

/// Indices of the pairs passing `filter` (sorted). Throws InputError for unknown names.
std::vector<int> SelectPairs(const Model& model, const std::vector<CollisionPair>& pairs, const PairFilter& filter);

}  // namespace motif
