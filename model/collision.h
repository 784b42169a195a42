#pragma once
/// Collision model: distances between the bodies of a Model, on FCL 0.7.
///
/// A CollisionModel is built once from a const Model. It holds one collision shape per
/// Geometry of every body (box, sphere, cylinder, capsule; STL meshes as the convex hull of
/// their vertices) and the list of body pairs to check. A CollisionData holds the per-query
/// state (world poses of the shapes, libccd objects, results); build one per CollisionModel
/// and per thread. Queries do not allocate (see "Allocation" below).
///
/// Roles of bodies (recomputed by UpdatePairs):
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
/// Distance of two shapes: signed, d > 0 separated (nearest points p_a on A, p_b on B,
/// in world coordinates), d < 0 penetrating (−d is the penetration depth, p_a is the point
/// of A deepest inside B and p_b that of B deepest inside A). The unit normal
/// n = (p_b − p_a)/d points from A towards B in both cases, so ∂d/∂q = nᵀ (J_T(p_b) − J_T(p_a))
/// with the translational point Jacobians of the two bodies at the nearest points (exact
/// wherever the nearest points are unique). Algorithms (all FCL 0.7 / its libccd):
///   sphere/capsule vs sphere/capsule  capsuleCapsuleDistance (a sphere is a capsule of
///                                     length 0): exact, signed, also when penetrating;
///   sphere vs box / cylinder          sphereBoxDistance / sphereCylinderDistance when
///                                     separated, sphereBoxIntersect / sphereCylinderIntersect
///                                     (exact depth) when penetrating;
///   box vs box                        GJK when separated, boxBox2 (separating axes, exact
///                                     depth) when penetrating;
///   any other pair (cylinder or capsule vs box or cylinder, anything vs a mesh hull)
///                                     libccd GJK (fcl::detail::GJKDistance, the routine
///                                     fcl::distance runs with GST_LIBCCD) when separated;
///                                     EPA or MPR when penetrating (PenetrationMethod).
/// GJK runs on libccd objects kept in CollisionData (fcl::distance would allocate two per
/// query). At exact touching (d = 0) the normal comes from MPR or the shape centres.
/// The distance of a body pair is the minimum over its shape pairs.
///
/// Allocation: no operator new per query; the first query after UpdatePairs may grow
/// CollisionData's buffers. libccd's EPA (kEpa, penetrating pairs of the last kind only)
/// mallocs its polytope; MPR does not allocate.
///
/// Meshes: binary and ASCII STL (scaled by Geometry::size) are represented by the convex
/// hull of their vertices (a conservative stand-in for the mesh: distances are never
/// larger than the mesh's). Other mesh formats are skipped and listed by skipped_shapes(); a
/// missing or malformed STL file is an InputError.
#include "model/kinematics.h"
#include "model/model.h"

#include <Eigen/Core>

#include <limits>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace motif {

namespace collision_internal {
struct ShapeStore;   // FCL shapes and mesh vertices (collision.cc)
struct CcdObject;    // per-query libccd object of one shape (collision.cc)
struct Scratch;      // reused output buffers of fcl's intersection tests (collision.cc)
}  // namespace collision_internal

/// How the depth of a penetrating pair is found when no exact method applies: that is, for
/// every pair but sphere/capsule vs sphere/capsule, sphere vs box/cylinder and box vs box.
enum class PenetrationMethod {
  /// libccd's own EPA (ccdGJKPenetration): minimal translation depth up to epa_tolerance;
  /// allocates its polytope with malloc. Falls back to MPR if it fails. Default.
  kEpa,
  /// libccd's Minkowski portal refinement (ccdMPRPenetration): allocation-free, but the depth
  /// is measured along a direction found from the shape centres: right for spheres and for
  /// face contacts near the centre line, far from minimal for a thin slab (a hand sunk into
  /// a table top is pushed out sideways).
  kMpr,
  /// FCL's EPA — what fcl::distance computes with GST_LIBCCD and enable_signed_distance.
  /// Warning: Debian's libfcl 0.7 is built with assertions, and its EPA asserts (aborting the
  /// process) on some near-degenerate polytopes, the more often the smaller epa_tolerance is
  /// (FCL issue #322). An assertion cannot be caught; a thrown FCL error falls back to MPR.
  kFclEpa,
};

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
};

enum class PairKind { kSelf, kEnvironment };
const char* PairKindName(PairKind kind);

enum class BodyRole { kNone, kRobot, kEnvironment, kAttached };
const char* BodyRoleName(BodyRole role);

/// One collision shape (one Geometry of a body).
struct CollisionShape {
  int body = -1;
  int geometry = -1;                  ///< index into Body::collisions
  Geometry::Kind kind = Geometry::Kind::kSphere;
  Iso3 X_BG = Iso3::Identity();       ///< pose of the shape in its body's frame
  double bounding_radius = 0.0;       ///< radius of a sphere about the shape origin enclosing it
};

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

class CollisionModel {
 public:
  /// Builds the shapes of every body of `model` and the pair list (UpdatePairs(model)).
  /// Throws InputError for invalid shape sizes (naming body and shape), a reference_q of the
  /// wrong size, or unknown body names in include/exclude.
  explicit CollisionModel(const Model& model, CollisionOptions options = {});
  ~CollisionModel();
  CollisionModel(const CollisionModel&);
  CollisionModel& operator=(const CollisionModel&);
  CollisionModel(CollisionModel&&) noexcept;
  CollisionModel& operator=(CollisionModel&&) noexcept;

  /// Rebuilds roles and pairs after a body-schema change (Model::Reparent). Robot–robot pairs
  /// are tested for exclusion at the reference configuration; pairs with an attached object
  /// at `q` (the configuration at which the schema changed, size nq), or at the reference
  /// configuration in the first overload. Pair indices from before are invalid afterwards.
  /// The model must have the bodies it had at construction (InputError otherwise).
  void UpdatePairs(const Model& model);
  void UpdatePairs(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q);

  const CollisionOptions& options() const { return options_; }
  const std::vector<CollisionShape>& shapes() const { return shapes_; }
  const std::vector<CollisionPair>& pairs() const { return pairs_; }
  const std::vector<ShapePair>& shape_pairs() const { return shape_pairs_; }
  int num_pairs() const { return static_cast<int>(pairs_.size()); }
  BodyRole role(int body) const { return roles_[body]; }
  int num_bodies() const { return static_cast<int>(roles_.size()); }
  /// "body 'x' shape 2: mesh 'foo.dae': only STL is read" for every shape left out.
  const std::vector<std::string>& skipped_shapes() const { return skipped_; }

  /// Index of the pair of bodies a and b (either order), or -1.
  int FindPair(int body_a, int body_b) const;
  /// Indices of the pairs passing `filter` (sorted). Throws InputError for unknown names.
  std::vector<int> SelectPairs(const Model& model, const PairFilter& filter) const;

  /// Number of joint groups between two bodies: moving joints on the tree path, where a run
  /// of moving joints connected only through bodies without shapes counts as one, and groups
  /// driven by a common coordinate (a mimic joint and its master: the two fingers of a
  /// parallel gripper) count once. 0 means rigidly connected.
  int JointSeparation(const Model& model, int body_a, int body_b) const;

 private:
  friend class CollisionData;
  friend struct CollisionAccess;
  void BuildPairs(const Model& model, const Eigen::VectorXd& q_attached, bool have_q_attached);

  CollisionOptions options_;
  std::vector<CollisionShape> shapes_;
  std::vector<int> body_first_shape_, body_num_shapes_;  // shapes are sorted by body
  std::shared_ptr<const collision_internal::ShapeStore> store_;
  std::vector<std::string> skipped_;
  std::vector<BodyRole> roles_;
  std::vector<CollisionPair> pairs_;
  std::vector<ShapePair> shape_pairs_;
  std::vector<int> all_pairs_;  // 0 .. num_pairs - 1
};

/// Result of one shape pair or one body pair.
struct PairDistance {
  double distance = std::numeric_limits<double>::infinity();  ///< signed [m]
  Vec3 p_WA = Vec3::Zero();           ///< nearest point on body_a's shape, world
  Vec3 p_WB = Vec3::Zero();           ///< nearest point on body_b's shape, world
  Vec3 normal = Vec3::UnitX();        ///< unit, (p_WB − p_WA)/distance: from A towards B
  int shape_pair = -1;                ///< the shape pair that attains it (body pairs)
  /// false: the shapes' bounding spheres are farther apart than the query's cutoff, so only
  /// the lower bound `distance` was computed (points are then the sphere centres' projections).
  bool exact = false;
};

/// Per-query state and results for one CollisionModel. Results of the last query:
/// shape_results[k] for shape_pairs()[k], pair_results[i] for pairs()[i] (entries of pairs
/// not in the query keep older values).
class CollisionData {
 public:
  explicit CollisionData(const CollisionModel& cmodel);
  ~CollisionData();
  CollisionData(CollisionData&&) noexcept;
  CollisionData& operator=(CollisionData&&) noexcept;

  std::vector<PairDistance> shape_results;
  std::vector<PairDistance> pair_results;

 private:
  friend struct CollisionAccess;
  std::shared_ptr<const collision_internal::ShapeStore> store_;
  std::unique_ptr<collision_internal::CcdObject[]> ccd_;
  std::vector<Iso3> X_WG_;
  std::vector<unsigned> stamp_, ccd_stamp_;  // shape pose / libccd pose valid for this query
  unsigned current_stamp_ = 0;
  std::unique_ptr<collision_internal::Scratch> scratch_;
};

/// Distances of the given pairs (indices into cmodel.pairs(); all pairs in the overloads
/// without `pairs`) at the body poses of `data` (after ForwardKinematics), into
/// cdata.pair_results: exact, unless the bounding spheres of all its shape pairs are at least
/// `cutoff` apart (then only that lower bound, exact = false). Within a body pair, a shape
/// pair whose bounding-sphere bound is not below the pair's minimum so far cannot be the
/// minimum; its shape_results entry gets only the bound (exact = false).
/// Throws InputError if `data` or `cdata` belong to another model or an index is out of range.
void ComputeDistances(const CollisionModel& cmodel, const Data& data, CollisionData& cdata,
                      double cutoff = std::numeric_limits<double>::infinity());
void ComputeDistances(const CollisionModel& cmodel, const Data& data, CollisionData& cdata,
                      std::span<const int> pairs, double cutoff = std::numeric_limits<double>::infinity());

/// The penalty h of one distance, for margin d_s > 0:
///   h(d) = (1 − d/d_s)³  for d < d_s,   0 otherwise.
/// Dimensionless, h(0) = 1, C² at d_s (h = h′ = h″ = 0 there), and it keeps growing for
/// d < 0 (h(−d_s) = 8). Writes h′(d) to *dh if given.
double ProximityPenalty(double d, double margin, double* dh = nullptr);

/// Proximity cost H(q) = Σ h(d_k) over the shape pairs k of the given body pairs (all pairs
/// without `pairs`), and adds its gradient ∂H/∂q = Σ h′(d_k) n_kᵀ (J_T(p_b) − J_T(p_a)) to
/// `grad` (size nq; pass an empty vector to skip it). Summing over shape pairs instead of
/// body-pair minima keeps H as smooth as h and the shape distances. Shape pairs whose
/// bounding spheres are at least `margin` apart are skipped (their h is 0). Fills cdata's
/// results of the pairs it evaluates. Throws InputError for margin ≤ 0, a grad of the wrong
/// size, or a mismatched model/data.
double ProximityCost(const CollisionModel& cmodel, const Model& model, const Data& data, CollisionData& cdata,
                     double margin, Eigen::Ref<Eigen::VectorXd> grad);
double ProximityCost(const CollisionModel& cmodel, const Model& model, const Data& data, CollisionData& cdata,
                     std::span<const int> pairs, double margin, Eigen::Ref<Eigen::VectorXd> grad);

/// Smallest signed distance over all pairs (or the given ones); +inf without pairs. Writes the
/// index of the closest pair to *pair (-1 without pairs). The running minimum is the cutoff
/// for the pairs after it, so other pairs' results in cdata may be lower bounds only.
double MinimumDistance(const CollisionModel& cmodel, const Data& data, CollisionData& cdata, int* pair = nullptr);
double MinimumDistance(const CollisionModel& cmodel, const Data& data, CollisionData& cdata,
                       std::span<const int> pairs, int* pair = nullptr);

struct ClosestPair {
  int pair = -1;
  std::string body_a, body_b;
  PairKind kind = PairKind::kSelf;
  PairDistance result;
};
/// The `count` closest pairs (all pairs computed exactly), nearest first. For reports
/// (`motif inspect`); allocates.
std::vector<ClosestPair> ClosestPairs(const CollisionModel& cmodel, const Model& model, const Data& data,
                                      CollisionData& cdata, int count);

/// Reads the triangle vertices of a binary or ASCII STL file, three per triangle, in the
/// file's units. Throws InputError naming the file if it is missing or malformed.
std::vector<Vec3> ReadStlVertices(const std::string& path);

}  // namespace motif
