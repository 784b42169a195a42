#pragma once
/// Collision proximity as a secondary cost for the IK null space (model/collision.h): the cubic
/// barrier of the distance residual (opt::DistanceResidual, activation.h), the same as the
/// optimiser's collision term,
///
///     H = w Σ_k h(d_k),   h(d) = b(d/d_s) = (1 − d/d_s)³ for d < d_s, else 0
///     ∂H/∂q = w Σ_k h′(d_k) n_kᵀ (J_T(p_b,k) − J_T(p_a,k))
///
/// summed over the shape pairs k of the selected body pairs, with the safety margin d_s.
/// The cost is C² in the distances but the nearest points of a polytope pair can jump, so
/// it offers no Hessian: keep it out of a rollout that is differentiated (DESIGN.md: put
/// proximity in the optimiser's cost, and use this in the reactive controller).
///
/// Holds a CollisionData (per-query state); not thread-safe, one per controller: Clone() gives
/// a copy with its own CollisionData. After a body-schema change the pairs are rebuilt: by
/// the controller (OnBodySchemaChange), or by UpdatePairs for a cost used on its own. The
/// selection survives the change: all pairs stay all pairs, a PairFilter is applied again
/// (so a newly carried object gets its pairs), an index list keeps the same body pairs.
#include "model/collision.h"
#include "solver/optim/residual.h"
#include "solver/secondary_cost.h"

#include <memory>
#include <vector>

namespace motif {

class CollisionCost final : public SecondaryCost {
 public:
  /// Keeps a copy of `cmodel`. margin d_s > 0 [m], weight w ≥ 0; pairs: indices into
  /// cmodel.pairs(), empty for all. Throws InputError for bad values or indices.
  CollisionCost(CollisionModel cmodel, double margin, double weight = 1.0, std::vector<int> pairs = {});
  /// The pairs passing `filter` (CollisionModel::SelectPairs; InputError for unknown names).
  CollisionCost(CollisionModel cmodel, const Model& model, const PairFilter& filter, double margin,
                double weight = 1.0);
  const char* name() const override { return "collision_proximity"; }
  std::unique_ptr<SecondaryCost> Clone() const override;
  /// Rebuilds the pairs at q (CollisionModel::UpdatePairs) and re-selects them (header).
  void OnBodySchemaChange(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q) override;

  /// Re-selects pairs after a body-schema change: cmodel.UpdatePairs(model, q), then `pairs`
  /// (indices into the new pair list; empty for all).
  void UpdatePairs(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q, std::vector<int> pairs = {});

  const CollisionModel& collision_model() const { return *cmodel_; }
  CollisionData& collision_data() { return residual_->collision_data(); }
  const std::vector<int>& pairs() const { return residual_->pairs(); }
  double margin() const { return margin_; }
  /// Smallest signed distance over the selected pairs at data's state (exact; allocation-free
  /// for separated shapes).
  double MinimumDistance(const Data& data);

 protected:
  double DoEvaluate(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) override;

 private:
  void SetPairs(std::vector<int> pairs);

  enum class Selection { kAll, kFilter, kBodyPairs };

  std::shared_ptr<CollisionModel> cmodel_;  // owned by this cost alone (Clone copies it)
  std::unique_ptr<opt::DistanceResidual> residual_;
  Selection selection_ = Selection::kAll;
  PairFilter filter_;
  double margin_, weight_;
  Eigen::VectorXd grad_;  // scratch
};

}  // namespace motif
