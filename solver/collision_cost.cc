#include "solver/collision_cost.h"

#include "model/error.h"

#include <cmath>
#include <span>

namespace motif {

CollisionCost::CollisionCost(CollisionModel cmodel, double margin, double weight, std::vector<int> pairs)
    : cmodel_(std::move(cmodel)), cdata_(cmodel_), margin_(margin), weight_(weight) {
  if (!(margin > 0.0) || !std::isfinite(margin))
    throw InputError("collision cost: margin must be > 0, got " + std::to_string(margin));
  if (!(weight >= 0.0) || !std::isfinite(weight))
    throw InputError("collision cost: weight must be >= 0, got " + std::to_string(weight));
  selection_ = pairs.empty() ? Selection::kAll : Selection::kBodyPairs;
  SetPairs(std::move(pairs));
}

CollisionCost::CollisionCost(CollisionModel cmodel, const Model& model, const PairFilter& filter, double margin,
                             double weight)
    : CollisionCost(std::move(cmodel), margin, weight) {
  selection_ = Selection::kFilter;
  filter_ = filter;
  pairs_ = cmodel_.SelectPairs(model, filter_);
}

std::unique_ptr<SecondaryCost> CollisionCost::Clone() const {
  auto c = std::make_unique<CollisionCost>(cmodel_, margin_, weight_);  // its own CollisionData
  c->selection_ = selection_;
  c->filter_ = filter_;
  c->pairs_ = pairs_;
  return c;
}

void CollisionCost::SetPairs(std::vector<int> pairs) {
  if (pairs.empty() && selection_ == Selection::kAll) {
    pairs.resize(cmodel_.num_pairs());
    for (int i = 0; i < cmodel_.num_pairs(); ++i) pairs[i] = i;
  }
  for (int p : pairs)
    if (p < 0 || p >= cmodel_.num_pairs())
      throw InputError("collision cost: pair index " + std::to_string(p) + " out of range [0, " +
                       std::to_string(cmodel_.num_pairs()) + ")");
  pairs_ = std::move(pairs);
}

void CollisionCost::UpdatePairs(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q, std::vector<int> pairs) {
  cmodel_.UpdatePairs(model, q);
  cdata_ = CollisionData(cmodel_);
  selection_ = pairs.empty() ? Selection::kAll : Selection::kBodyPairs;
  SetPairs(std::move(pairs));
}

void CollisionCost::OnBodySchemaChange(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q) {
  std::vector<std::pair<int, int>> bodies;
  for (int p : pairs_) bodies.emplace_back(cmodel_.pairs()[p].body_a, cmodel_.pairs()[p].body_b);
  cmodel_.UpdatePairs(model, q);
  cdata_ = CollisionData(cmodel_);
  std::vector<int> pairs;
  switch (selection_) {
    case Selection::kAll:
      break;
    case Selection::kFilter:
      pairs = cmodel_.SelectPairs(model, filter_);
      break;
    case Selection::kBodyPairs:
      for (const auto& [a, b] : bodies)
        if (const int i = cmodel_.FindPair(a, b); i >= 0) pairs.push_back(i);
      break;
  }
  SetPairs(std::move(pairs));
}

double CollisionCost::MinimumDistance(const Data& data) {
  return motif::MinimumDistance(cmodel_, data, cdata_, std::span<const int>(pairs_));
}

double CollisionCost::DoEvaluate(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) {
  if (grad_.size() != model.nq()) grad_.resize(model.nq());
  grad_.setZero();
  const double H = ProximityCost(cmodel_, model, data, cdata_, std::span<const int>(pairs_), margin_, grad_);
  gradient += weight_ * grad_;
  return weight_ * H;
}

}  // namespace motif
