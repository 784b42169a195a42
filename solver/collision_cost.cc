#include "solver/collision_cost.h"

#include "model/error.h"
#include "solver/optim/activation.h"

#include <cmath>
#include <span>

namespace motif {

CollisionCost::CollisionCost(CollisionModel cmodel, double margin, double weight, std::vector<int> pairs)
    : cmodel_(std::make_shared<CollisionModel>(std::move(cmodel))), margin_(margin), weight_(weight) {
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
  SetPairs(cmodel_->SelectPairs(model, filter_));
}

std::unique_ptr<SecondaryCost> CollisionCost::Clone() const {
  // A deep copy of the collision model: a clone's body-schema change must not reach this one.
  auto c = std::make_unique<CollisionCost>(*cmodel_, margin_, weight_);
  c->selection_ = selection_;
  c->filter_ = filter_;
  c->SetPairs(residual_->pairs());
  return c;
}

void CollisionCost::SetPairs(std::vector<int> pairs) {
  if (pairs.empty() && selection_ == Selection::kAll) {
    pairs.resize(cmodel_->num_pairs());
    for (int i = 0; i < cmodel_->num_pairs(); ++i) pairs[i] = i;
  }
  for (int p : pairs)
    if (p < 0 || p >= cmodel_->num_pairs())
      throw InputError("collision cost: pair index " + std::to_string(p) + " out of range [0, " +
                       std::to_string(cmodel_->num_pairs()) + ")");
  residual_ = std::make_unique<opt::DistanceResidual>(cmodel_, std::move(pairs), margin_);
}

void CollisionCost::UpdatePairs(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q, std::vector<int> pairs) {
  residual_.reset();  // holds a CollisionData of the old pair list
  cmodel_->UpdatePairs(model, q);
  selection_ = pairs.empty() ? Selection::kAll : Selection::kBodyPairs;
  SetPairs(std::move(pairs));
}

void CollisionCost::OnBodySchemaChange(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q) {
  std::vector<std::pair<int, int>> bodies;
  for (int p : residual_->pairs()) bodies.emplace_back(cmodel_->pairs()[p].body_a, cmodel_->pairs()[p].body_b);
  residual_.reset();
  cmodel_->UpdatePairs(model, q);
  std::vector<int> pairs;
  switch (selection_) {
    case Selection::kAll:
      break;
    case Selection::kFilter:
      pairs = cmodel_->SelectPairs(model, filter_);
      break;
    case Selection::kBodyPairs:
      for (const auto& [a, b] : bodies)
        if (const int i = cmodel_->FindPair(a, b); i >= 0) pairs.push_back(i);
      break;
  }
  SetPairs(std::move(pairs));
}

double CollisionCost::MinimumDistance(const Data& data) {
  return motif::MinimumDistance(*cmodel_, data, residual_->collision_data(), std::span<const int>(residual_->pairs()));
}

double CollisionCost::DoEvaluate(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) {
  if (grad_.size() != model.nq()) grad_.resize(model.nq());
  grad_.setZero();
  residual_->Compute(model, data);
  double H = 0.0;
  for (int k = 0; k < residual_->size(); ++k) {
    const PairDistance& r = residual_->result(k);
    if (!r.exact || r.distance >= margin_) continue;
    const opt::ScalarActivation h = opt::BarrierOfScaled(r.distance, margin_);
    H += h.value;
    residual_->AddRowTimes(model, data, k, h.d1, grad_);
  }
  gradient += weight_ * grad_;
  return weight_ * H;
}

}  // namespace motif
