#pragma once
/// Collision model: distances between the bodies of a Model, on FCL 0.7.
///
/// Three parts, one file each:
///   model/collision_shapes.h  the shapes of the bodies (ShapeSet) and the signed distance of
///                             two shapes with its algorithms (ShapeQuery, the narrow phase);
///   model/collision_pairs.h   roles of bodies and the rules that choose the body pairs
///                             (CollisionOptions, CollisionPair, PairFilter);
///   model/collision.h         (this file) CollisionModel = shapes + pairs of one Model,
///                             CollisionData = per-query state, and the queries over body
///                             pairs: distances, minimum distance, proximity cost.
///
/// A CollisionModel is built once from a const Model. Its shapes never change; its pair
/// list is rebuilt by UpdatePairs after a body-schema change. A CollisionData holds the
/// per-query state (world poses of the shapes, libccd objects, results); build one per
/// CollisionModel and per thread. Queries do not allocate (see "Allocation" below).
///
/// The distance of a body pair is the minimum over its shape pairs.
///
/// Allocation: no operator new per query; the first query after UpdatePairs may grow
/// CollisionData's buffers. libccd's EPA (kEpa, penetrating pairs of the last kind only)
/// mallocs its polytope; MPR does not allocate.
#include "model/collision_pairs.h"
#include "model/collision_shapes.h"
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
  const std::vector<CollisionShape>& shapes() const { return shapes_->shapes(); }
  /// The shapes, shared by copies of this model (immutable).
  const std::shared_ptr<const ShapeSet>& shape_set() const { return shapes_; }
  const std::vector<CollisionPair>& pairs() const { return pairs_; }
  const std::vector<ShapePair>& shape_pairs() const { return shape_pairs_; }
  /// 0 .. num_pairs() − 1, for the queries over all pairs.
  std::span<const int> all_pairs() const { return all_pairs_; }
  int num_pairs() const { return static_cast<int>(pairs_.size()); }
  BodyRole role(int body) const { return roles_[body]; }
  int num_bodies() const { return static_cast<int>(roles_.size()); }
  /// "body 'x' shape 2: mesh 'foo.obj': only STL and COLLADA (.dae) meshes are read" for every shape left out.
  const std::vector<std::string>& skipped_shapes() const { return shapes_->skipped(); }

  /// Index of the pair of bodies a and b (either order), or -1.
  int FindPair(int body_a, int body_b) const;
  /// Indices of the pairs passing `filter` (sorted). Throws InputError for unknown names.
  std::vector<int> SelectPairs(const Model& model, const PairFilter& filter) const;

  /// motif::JointSeparation (collision_pairs.h) with this model's shapes.
  int JointSeparation(const Model& model, int body_a, int body_b) const;

 private:
  void BuildPairs(const Model& model, const Eigen::VectorXd& q_attached, bool have_q_attached);

  CollisionOptions options_;
  std::shared_ptr<const ShapeSet> shapes_;
  std::vector<BodyRole> roles_;
  std::vector<CollisionPair> pairs_;
  std::vector<ShapePair> shape_pairs_;
  std::vector<int> all_pairs_;  // 0 .. num_pairs - 1
};

/// Per-query state and results for one CollisionModel. Results of the last query:
/// shape_results[k] for shape_pairs()[k], pair_results[i] for pairs()[i] (entries of pairs
/// not in the query keep older values). An independent copy for another thread is
/// CollisionData(cmodel), not a copy of this one.
class CollisionData {
 public:
  explicit CollisionData(const CollisionModel& cmodel);
  ~CollisionData();
  CollisionData(CollisionData&&) noexcept;
  CollisionData& operator=(CollisionData&&) noexcept;

  std::vector<PairDistance> shape_results;
  std::vector<PairDistance> pair_results;
  /// The narrow-phase state the queries below use (shape poses, libccd objects).
  ShapeQuery narrow_phase;

  /// Temporal coherence for ProximityCost along one trajectory: after BeginSequence, the
  /// proximity queries on this CollisionData are taken as successive states of one motion.
  /// A shape pair whose lower bound b (bounding spheres or separating axis) was at least the
  /// margin at some earlier state of the sequence is skipped while b minus the largest
  /// displacement of any point of its two shapes since then, ≤ Σ (|Δc| + r ‖ΔR‖_F) over the
  /// states (c the shape's origin, R its rotation, r its bounding radius), is still at least
  /// the margin: its distance cannot be below the margin, so its penalty is 0 as before, and
  /// the cost, gradient and results of the pairs within the margin are unchanged. The skipped
  /// pair's shape_results entry keeps that decayed bound (exact = false). EndSequence (or
  /// BeginSequence again) forgets it all; the other queries ignore it.
  void BeginSequence();
  void EndSequence() {
    in_sequence_ = false;
    skips_ = 0;
  }
  bool in_sequence() const { return in_sequence_; }
  /// Shape pairs the last proximity query skipped by temporal coherence.
  int coherence_skips() const { return skips_; }

 private:
  friend struct CollisionCoherence;
  struct ShapeTravel {
    Iso3 last = Iso3::Identity();
    double travel = 0.0;       // bound on the displacement of any point since the sequence began
    unsigned query = 0;        // query of `last` (0: not seen in this sequence)
  };
  struct PairBound {
    double lower = 0.0;        // a lower bound of the distance at the check …
    double travel_at = 0.0;    // … when the two shapes' travel summed to this
    bool valid = false;
  };
  bool in_sequence_ = false;
  unsigned query_ = 0;
  int skips_ = 0;
  std::vector<ShapeTravel> travel_;
  std::vector<PairBound> bounds_;
};

/// Distances of the given pairs (indices into cmodel.pairs(); all pairs in the overloads
/// without `pairs`) at the body poses of `data` (after ForwardKinematics), into
/// cdata.pair_results: exact, unless a lower bound of every one of its shape pairs (bounding
/// spheres, or a separating axis: ShapeQuery::Distance) is at least `cutoff` (then only that
/// bound, exact = false). Within a body pair, a shape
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
/// body-pair minima keeps H as smooth as h and the shape distances. Shape pairs with a lower
/// bound of at least `margin` (bounding spheres or a separating axis) are skipped before the
/// narrow phase (their h is 0). Fills cdata's
/// results of the pairs it evaluates. Throws InputError for margin ≤ 0, a grad of the wrong
/// size, or a mismatched model/data. Within a sequence (CollisionData::BeginSequence), pairs
/// far from the margin are skipped by temporal coherence, with the same cost and gradient.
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

}  // namespace motif
