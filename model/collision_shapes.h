#pragma once
/// Collision shapes and the distance of two shapes (the narrow phase), on FCL 0.7.
///
/// A ShapeSet holds one collision shape per Geometry of every body of a Model (box, sphere,
/// cylinder, capsule; STL and COLLADA meshes as the convex hull of their vertices), built once and never
/// changed: copies of a CollisionModel share it. A ShapeQuery holds the per-query state of one
/// ShapeSet (world poses of the shapes, libccd objects, scratch of fcl's contact tests); each
/// CollisionData owns one, so one per thread.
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
/// GJK runs on libccd objects kept in the ShapeQuery (fcl::distance would allocate two per
/// query). At exact touching (d = 0) the normal comes from MPR or the shape centres.
///
/// Allocation: no operator new per query. libccd's EPA (kEpa, penetrating pairs of the last
/// kind only) mallocs its polytope; MPR does not allocate.
///
/// Meshes: binary and ASCII STL, and COLLADA (.dae, read with assimp: model/collada.h), scaled
/// by Geometry::size, are represented by the convex hull of their vertices (a conservative
/// stand-in for the mesh: distances are never larger than the mesh's). Other mesh formats are
/// skipped and listed by skipped(); a missing or malformed STL or COLLADA file is an
/// InputError.
#include "model/kinematics.h"
#include "model/model.h"

#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace motif {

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

/// Tolerances of the narrow phase (the fields of the same names in CollisionOptions).
struct NarrowPhaseOptions {
  double gjk_tolerance = 1e-12;       ///< libccd GJK: stop when the distance improves by less [m]
  int gjk_max_iterations = 1000;
  PenetrationMethod penetration = PenetrationMethod::kEpa;
  double epa_tolerance = 1e-6;        ///< EPA: stop when the depth bounds are this close [m]
};

/// One collision shape (one Geometry of a body).
struct CollisionShape {
  int body = -1;
  int geometry = -1;                  ///< index into Body::collisions
  Geometry::Kind kind = Geometry::Kind::kSphere;
  Iso3 X_BG = Iso3::Identity();       ///< pose of the shape in its body's frame
  double bounding_radius = 0.0;       ///< radius of a sphere about the shape origin enclosing it
};

/// Result of one shape pair or one body pair.
struct PairDistance {
  double distance = std::numeric_limits<double>::infinity();  ///< signed [m]
  Vec3 p_WA = Vec3::Zero();           ///< nearest point on body_a's shape, world
  Vec3 p_WB = Vec3::Zero();           ///< nearest point on body_b's shape, world
  Vec3 normal = Vec3::UnitX();        ///< unit, (p_WB − p_WA)/distance: from A towards B
  int shape_pair = -1;                ///< the shape pair that attains it (body pairs)
  /// false: a lower bound of the distance (the bounding spheres', or the gap of the shapes'
  /// projections on a separating axis) is at least the query's cutoff, so only that bound
  /// `distance` was computed (points are then the shape centres moved by their bounding radii
  /// along `normal`).
  bool exact = false;
};

namespace collision_internal {
struct FclShapes;    // FCL shapes and mesh vertices (collision_shapes.cc)
struct CcdObject;    // per-query libccd object of one shape (collision_shapes.cc)
struct Scratch;      // reused output buffers of fcl's intersection tests (collision_shapes.cc)
}  // namespace collision_internal

/// The collision shapes of every body of a Model, sorted by body. Immutable after construction.
class ShapeSet {
 public:
  /// Throws InputError for invalid shape sizes (naming body and shape) or a missing or
  /// malformed STL file.
  explicit ShapeSet(const Model& model);
  ~ShapeSet();
  ShapeSet(const ShapeSet&) = delete;
  ShapeSet& operator=(const ShapeSet&) = delete;

  const std::vector<CollisionShape>& shapes() const { return shapes_; }
  int num_shapes() const { return static_cast<int>(shapes_.size()); }
  int num_bodies() const { return static_cast<int>(body_first_.size()); }
  /// Shapes of body b: [body_first_shape(b), body_first_shape(b) + body_num_shapes(b)).
  int body_first_shape(int b) const { return body_first_[b]; }
  int body_num_shapes(int b) const { return body_num_[b]; }
  /// "body 'x' shape 2: mesh 'foo.obj': only STL and COLLADA (.dae) meshes are read" for every shape left out.
  const std::vector<std::string>& skipped() const { return skipped_; }

 private:
  friend class ShapeQuery;
  std::vector<CollisionShape> shapes_;
  std::vector<int> body_first_, body_num_;
  std::vector<std::string> skipped_;
  std::unique_ptr<collision_internal::FclShapes> fcl_;
};

/// Per-query narrow-phase state of one ShapeSet. A query (one call of the pair-level
/// functions in collision.h) starts with NewQuery(); shape poses and libccd objects are then
/// computed once per query, on first use, from the body poses of the given Data.
class ShapeQuery {
 public:
  ShapeQuery(std::shared_ptr<const ShapeSet> set, const NarrowPhaseOptions& options);
  ~ShapeQuery();
  ShapeQuery(ShapeQuery&&) noexcept;
  ShapeQuery& operator=(ShapeQuery&&) noexcept;

  const ShapeSet* set() const { return set_.get(); }
  const NarrowPhaseOptions& options() const { return options_; }

  /// Forgets the shape poses of the previous query.
  void NewQuery();
  /// World pose of shape s at the body poses of `data`.
  const Iso3& Pose(const Data& data, int s);
  /// Lower bound of the distance of shapes sa and sb from their bounding spheres.
  double Bound(const Data& data, int sa, int sb);
  /// Signed distance of shapes sa and sb into r (all fields but shape_pair). If a lower bound
  /// is at least `cutoff` (first the bounding spheres; for a finite cutoff then the projections
  /// on the centre line and on the shapes' own axes), only that bound (exact = false).
  void Distance(const Data& data, int sa, int sb, double cutoff, PairDistance& r);

 private:
  void* Ccd(const Data& data, int s);
  void Penetration(const Data& data, int sa, int sb, PairDistance& r);
  void Libccd(const Data& data, int sa, int sb, PairDistance& r);
  bool DeepestContact(bool flip, PairDistance& r) const;

  std::shared_ptr<const ShapeSet> set_;
  NarrowPhaseOptions options_;
  std::unique_ptr<collision_internal::CcdObject[]> ccd_;
  std::vector<Iso3> X_WG_;
  std::vector<unsigned> stamp_, ccd_stamp_;  // shape pose / libccd pose valid for this query
  unsigned current_stamp_ = 0;
  std::unique_ptr<collision_internal::Scratch> scratch_;
};

/// Reads the triangle vertices of a binary or ASCII STL file, three per triangle, in the
/// file's units. Throws InputError naming the file if it is missing or malformed.
std::vector<Vec3> ReadStlVertices(const std::string& path);

}  // namespace motif
