#include "model/collision.h"

#include "model/error.h"

#include <algorithm>
#include <cmath>

namespace motif {

namespace {

// Resizes the result buffers (only after UpdatePairs: the pair list may have changed size)
// and starts a new query.
void BeginQuery(const CollisionModel& cm, const Data& data, CollisionData& cd) {
  if (static_cast<int>(data.X_WB.size()) != cm.num_bodies())
    throw InputError("collision query: Data has " + std::to_string(data.X_WB.size()) +
                     " bodies, the collision model " + std::to_string(cm.num_bodies()) +
                     " (build the CollisionModel for this Model)");
  if (cd.narrow_phase.set() != cm.shape_set().get())
    throw InputError("collision query: CollisionData was built for another CollisionModel");
  if (cd.shape_results.size() != cm.shape_pairs().size()) cd.shape_results.resize(cm.shape_pairs().size());
  if (cd.pair_results.size() != cm.pairs().size()) cd.pair_results.resize(cm.pairs().size());
  cd.narrow_phase.NewQuery();
}

// Distance of shape pair k into r.
void ShapePairDistance(const CollisionModel& cm, const Data& data, CollisionData& cd, int k, double cutoff,
                       PairDistance& r) {
  const ShapePair& sp = cm.shape_pairs()[k];
  r.shape_pair = k;
  cd.narrow_phase.Distance(data, sp.shape_a, sp.shape_b, cutoff, r);
}

// Distance of body pair i (minimum over its shape pairs) into cd.pair_results[i]. The shape
// pair with the smallest bound goes first; the others are computed exactly only if their
// bound is below the minimum so far (and below `cutoff`).
const PairDistance& PairMinimum(const CollisionModel& cm, const Data& data, CollisionData& cd, int i, double cutoff) {
  const CollisionPair& p = cm.pairs()[i];
  const int first = p.first_shape_pair, n = p.num_shape_pairs;
  int k0 = first;
  if (n > 1) {
    double b0 = std::numeric_limits<double>::infinity();
    for (int k = first; k < first + n; ++k) {
      const ShapePair& sp = cm.shape_pairs()[k];
      const double b = cd.narrow_phase.Bound(data, sp.shape_a, sp.shape_b);
      if (b < b0) {
        b0 = b;
        k0 = k;
      }
    }
  }
  PairDistance& pr = cd.pair_results[i];
  pr = PairDistance{};
  double best = cutoff;
  auto take = [&](int k) {
    PairDistance& r = cd.shape_results[k];
    ShapePairDistance(cm, data, cd, k, best, r);
    if (r.exact) {
      if (!pr.exact || r.distance < pr.distance) pr = r;
      best = std::min(best, r.distance);
    } else if (!pr.exact && (pr.shape_pair < 0 || r.distance < pr.distance)) {
      pr = r;
    }
  };
  take(k0);
  for (int k = first; k < first + n; ++k)
    if (k != k0) take(k);
  return pr;
}

// Distances of the listed pairs; `running_min`: use the best distance so far as cutoff.
void Distances(const CollisionModel& cm, const Data& data, CollisionData& cd, std::span<const int> pairs,
               double cutoff, bool running_min, int* best_pair, double* best) {
  BeginQuery(cm, data, cd);
  const int np = cm.num_pairs();
  double best_d = std::numeric_limits<double>::infinity();
  int best_i = -1;
  for (int i : pairs) {
    if (i < 0 || i >= np)
      throw InputError("collision query: pair index " + std::to_string(i) + " out of range [0, " +
                       std::to_string(np) + ")");
    const PairDistance& pr = PairMinimum(cm, data, cd, i, running_min ? std::min(cutoff, best_d) : cutoff);
    if (pr.exact && pr.distance < best_d) {
      best_d = pr.distance;
      best_i = i;
    }
  }
  if (best) *best = best_d;
  if (best_pair) *best_pair = best_i;
}

}  // namespace

// CollisionData's temporal coherence (collision.h, BeginSequence), used by Cost below.
struct CollisionCoherence {
  // Starts a query of the sequence.
  static void NewQuery(const CollisionModel& cm, CollisionData& cd) {
    if (cd.travel_.size() != static_cast<std::size_t>(cm.shape_set()->num_shapes()))
      cd.travel_.assign(cm.shape_set()->num_shapes(), CollisionData::ShapeTravel{});
    if (cd.bounds_.size() != cm.shape_pairs().size()) cd.bounds_.assign(cm.shape_pairs().size(), CollisionData::PairBound{});
    ++cd.query_;
    cd.skips_ = 0;
  }
  // Travel of shape s up to this query: the displacement of its points since the last update
  // is at most |Δc| + r ‖ΔR‖_F (|R'p − Rp| ≤ ‖R' − R‖₂ |p| ≤ ‖R' − R‖_F r).
  static double Travel(const CollisionModel& cm, const Data& data, CollisionData& cd, int s) {
    CollisionData::ShapeTravel& st = cd.travel_[s];
    if (st.query == cd.query_) return st.travel;
    const Iso3& X = cd.narrow_phase.Pose(data, s);
    if (st.query != 0)
      st.travel += (X.translation() - st.last.translation()).norm() +
                   cm.shape_set()->shapes()[s].bounding_radius * (X.linear() - st.last.linear()).norm();
    st.last = X;
    st.query = cd.query_;
    return st.travel;
  }
  // Whether shape pair k is still at least `margin` apart; then r gets the decayed bound.
  static bool Skip(const CollisionModel& cm, const Data& data, CollisionData& cd, int k, double margin,
                   PairDistance& r) {
    CollisionData::PairBound& b = cd.bounds_[k];
    if (!b.valid) return false;
    const ShapePair& sp = cm.shape_pairs()[k];
    const double moved = Travel(cm, data, cd, sp.shape_a) + Travel(cm, data, cd, sp.shape_b) - b.travel_at;
    if (!(b.lower - moved >= margin)) return false;
    r.exact = false;
    r.distance = b.lower - moved;
    r.shape_pair = k;
    ++cd.skips_;
    return true;
  }
  // After the narrow phase of shape pair k: remember a bound at least the margin.
  static void Record(const CollisionModel& cm, const Data& data, CollisionData& cd, int k, double margin,
                     const PairDistance& r) {
    CollisionData::PairBound& b = cd.bounds_[k];
    b.valid = !r.exact && r.distance >= margin && std::isfinite(r.distance);
    if (!b.valid) return;
    const ShapePair& sp = cm.shape_pairs()[k];
    b.lower = r.distance;
    b.travel_at = Travel(cm, data, cd, sp.shape_a) + Travel(cm, data, cd, sp.shape_b);
  }
};

void CollisionData::BeginSequence() {
  in_sequence_ = true;
  for (auto& t : travel_) t = ShapeTravel{};
  for (auto& b : bounds_) b.valid = false;
}

namespace {

double Cost(const CollisionModel& cm, const Model& model, const Data& data, CollisionData& cd,
            std::span<const int> pairs, double margin, Eigen::Ref<Eigen::VectorXd>& grad) {
  if (!(margin > 0.0) || !std::isfinite(margin))
    throw InputError("proximity cost: margin must be a finite number > 0, got " + std::to_string(margin));
  const bool with_grad = grad.size() > 0;
  if (with_grad && grad.size() != model.nq())
    throw InputError("proximity cost: gradient has " + std::to_string(grad.size()) + " entries, expected nq = " +
                     std::to_string(model.nq()));
  BeginQuery(cm, data, cd);
  const bool coherent = cd.in_sequence();
  if (coherent) CollisionCoherence::NewQuery(cm, cd);
  const int np = cm.num_pairs();
  double H = 0.0;
  for (int i : pairs) {
    if (i < 0 || i >= np)
      throw InputError("proximity cost: pair index " + std::to_string(i) + " out of range [0, " +
                       std::to_string(np) + ")");
    const CollisionPair& p = cm.pairs()[i];
    PairDistance& pr = cd.pair_results[i];
    pr = PairDistance{};
    for (int k = p.first_shape_pair; k < p.first_shape_pair + p.num_shape_pairs; ++k) {
      PairDistance& r = cd.shape_results[k];
      if (coherent && CollisionCoherence::Skip(cm, data, cd, k, margin, r)) {
        if (r.distance < pr.distance || pr.shape_pair < 0) pr = r;
        continue;
      }
      ShapePairDistance(cm, data, cd, k, margin, r);
      if (coherent) CollisionCoherence::Record(cm, data, cd, k, margin, r);
      if (r.distance < pr.distance || pr.shape_pair < 0) pr = r;
      if (!r.exact || r.distance >= margin) continue;
      double dh = 0.0;
      H += ProximityPenalty(r.distance, margin, &dh);
      if (with_grad) {
        AddPointJacobianTransposeTimes(model, data, p.body_b, r.p_WB, r.normal, dh, grad);
        AddPointJacobianTransposeTimes(model, data, p.body_a, r.p_WA, r.normal, -dh, grad);
      }
    }
  }
  return H;
}

}  // namespace

// ---- CollisionModel ---------------------------------------------------------------------

CollisionModel::CollisionModel(const Model& model, CollisionOptions options) : options_(std::move(options)) {
  if (options_.reference_q.size() != 0 && options_.reference_q.size() != model.nq())
    throw InputError("collision model: reference_q has " + std::to_string(options_.reference_q.size()) +
                     " entries, model '" + model.name() + "' has " + std::to_string(model.nq()) + " coordinates");
  if (!(options_.gjk_tolerance > 0.0) || !(options_.epa_tolerance > 0.0))
    throw InputError("collision model: gjk_tolerance and epa_tolerance must be > 0, got " +
                     std::to_string(options_.gjk_tolerance) + " and " + std::to_string(options_.epa_tolerance));
  shapes_ = std::make_shared<const ShapeSet>(model);
  roles_.assign(model.num_bodies(), BodyRole::kNone);
  UpdatePairs(model);
}

CollisionModel::~CollisionModel() = default;
CollisionModel::CollisionModel(const CollisionModel&) = default;
CollisionModel& CollisionModel::operator=(const CollisionModel&) = default;
CollisionModel::CollisionModel(CollisionModel&&) noexcept = default;
CollisionModel& CollisionModel::operator=(CollisionModel&&) noexcept = default;

void CollisionModel::UpdatePairs(const Model& model) { BuildPairs(model, Eigen::VectorXd(), false); }

void CollisionModel::UpdatePairs(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (q.size() != model.nq())
    throw InputError("collision pairs: q has " + std::to_string(q.size()) + " entries, model '" + model.name() +
                     "' has " + std::to_string(model.nq()) + " coordinates");
  BuildPairs(model, q, true);
}

int CollisionModel::JointSeparation(const Model& model, int a, int b) const {
  return motif::JointSeparation(model, *shapes_, a, b);
}

int CollisionModel::FindPair(int body_a, int body_b) const {
  for (int i = 0; i < num_pairs(); ++i) {
    const CollisionPair& p = pairs_[i];
    if ((p.body_a == body_a && p.body_b == body_b) || (p.body_a == body_b && p.body_b == body_a)) return i;
  }
  return -1;
}

std::vector<int> CollisionModel::SelectPairs(const Model& model, const PairFilter& filter) const {
  return motif::SelectPairs(model, pairs_, filter);
}

void CollisionModel::BuildPairs(const Model& model, const Eigen::VectorXd& q_attached, bool have_q_attached) {
  const int nb = model.num_bodies();
  if (nb != num_bodies())
    throw InputError("collision pairs: model '" + model.name() + "' has " + std::to_string(nb) +
                     " bodies, the collision model was built for " + std::to_string(num_bodies()) +
                     " (build a new CollisionModel after Model::AddBody)");
  roles_ = AssignRoles(model);
  const std::vector<PairCandidate> candidates = CandidatePairs(model, *shapes_, roles_, options_, have_q_attached);
  auto fill = [&](const std::vector<PairCandidate>& list) {
    FillPairs(*shapes_, list, pairs_, shape_pairs_);
    all_pairs_.resize(pairs_.size());
    for (std::size_t i = 0; i < all_pairs_.size(); ++i) all_pairs_[i] = static_cast<int>(i);
  };
  fill(candidates);

  // Distance test of self pairs at the reference / attach configuration.
  bool any1 = false, any2 = false;
  for (const PairCandidate& c : candidates) {
    any1 |= c.test == 1;
    any2 |= c.test == 2;
  }
  if (!any1 && !any2) return;
  std::vector<double> d1, d2;
  auto distances_at = [&](const Eigen::VectorXd& q, std::vector<double>& out) {
    Data data(model);
    ForwardKinematics(model, data, q);
    CollisionData cd(*this);
    ComputeDistances(*this, data, cd);
    out.resize(pairs_.size());
    for (std::size_t i = 0; i < pairs_.size(); ++i) out[i] = cd.pair_results[i].distance;
  };
  if (any1) {
    Eigen::VectorXd q_ref = options_.reference_q;
    if (q_ref.size() == 0) {
      q_ref = Eigen::VectorXd::Zero(model.nq());
      ClampToLimits(model, q_ref);
    }
    distances_at(q_ref, d1);
  }
  if (any2) distances_at(q_attached, d2);
  std::vector<PairCandidate> kept;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const PairCandidate& c = candidates[i];
    if (c.test == 1 && d1[i] <= options_.reference_clearance) continue;
    if (c.test == 2 && d2[i] <= options_.reference_clearance) continue;
    kept.push_back(c);
  }
  fill(kept);
}

// ---- CollisionData ----------------------------------------------------------------------

CollisionData::CollisionData(const CollisionModel& cm)
    : shape_results(cm.shape_pairs().size()),
      pair_results(cm.pairs().size()),
      narrow_phase(cm.shape_set(), cm.options().narrow_phase()) {}

CollisionData::~CollisionData() = default;
CollisionData::CollisionData(CollisionData&&) noexcept = default;
CollisionData& CollisionData::operator=(CollisionData&&) noexcept = default;

// ---- queries ----------------------------------------------------------------------------

void ComputeDistances(const CollisionModel& cm, const Data& data, CollisionData& cd, double cutoff) {
  Distances(cm, data, cd, cm.all_pairs(), cutoff, false, nullptr, nullptr);
}

void ComputeDistances(const CollisionModel& cm, const Data& data, CollisionData& cd, std::span<const int> pairs,
                      double cutoff) {
  Distances(cm, data, cd, pairs, cutoff, false, nullptr, nullptr);
}

double ProximityPenalty(double d, double margin, double* dh) {
  if (d >= margin) {
    if (dh) *dh = 0.0;
    return 0.0;
  }
  const double u = 1.0 - d / margin;
  if (dh) *dh = -3.0 * u * u / margin;
  return u * u * u;
}

double ProximityCost(const CollisionModel& cm, const Model& model, const Data& data, CollisionData& cd, double margin,
                     Eigen::Ref<Eigen::VectorXd> grad) {
  return Cost(cm, model, data, cd, cm.all_pairs(), margin, grad);
}

double ProximityCost(const CollisionModel& cm, const Model& model, const Data& data, CollisionData& cd,
                     std::span<const int> pairs, double margin, Eigen::Ref<Eigen::VectorXd> grad) {
  return Cost(cm, model, data, cd, pairs, margin, grad);
}

double MinimumDistance(const CollisionModel& cm, const Data& data, CollisionData& cd, int* pair) {
  return MinimumDistance(cm, data, cd, cm.all_pairs(), pair);
}

double MinimumDistance(const CollisionModel& cm, const Data& data, CollisionData& cd, std::span<const int> pairs,
                       int* pair) {
  double best = 0.0;
  Distances(cm, data, cd, pairs, std::numeric_limits<double>::infinity(), true, pair, &best);
  return best;
}

std::vector<ClosestPair> ClosestPairs(const CollisionModel& cm, const Model& model, const Data& data,
                                      CollisionData& cd, int count) {
  ComputeDistances(cm, data, cd);
  std::vector<int> order(cm.num_pairs());
  for (int i = 0; i < cm.num_pairs(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](int x, int y) { return cd.pair_results[x].distance < cd.pair_results[y].distance; });
  if (count >= 0 && static_cast<int>(order.size()) > count) order.resize(count);
  std::vector<ClosestPair> out;
  for (int i : order) {
    const CollisionPair& p = cm.pairs()[i];
    out.push_back({i, model.body(p.body_a).name, model.body(p.body_b).name, p.kind, cd.pair_results[i]});
  }
  return out;
}

}  // namespace motif
