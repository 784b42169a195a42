#pragma once
/// The imitated task descriptors of a movement, expressed in L2's task frame F
/// (solver/learning/task_space.h, "Task frames and invariance"): the same frames as the
/// primitive's statistics.
///
///   position  x = R_WFᵀ (p_W1 − p_W2)                    J = R_WFᵀ (…) of the plain descriptor
///   polar     (θ, φ) of L1's axis in F: θ as in L2's frame (kAxial) or in the world
///             (kSpherical, whose F has the world's vertical), φ shifted by the heading.
/// For kNone these are the plain PositionTask(L1, L2, L2) and PolarTask(L1, L2). For kAxial,
/// R_WF = R_W2 Rz(δ): the plain descriptors in L2's frame, rotated by the constant Rz(δ)ᵀ
/// (position) or with φ − δ (polar). For kSpherical, R_WF = Rz(ψ): the descriptors relative to
/// L2 in world axes, rotated by Rz(ψ)ᵀ, or with φ − ψ. The heading (δ or ψ) is fixed at the
/// movement's start, so the Jacobians are those of the plain descriptors, turned.
#include "model/tasks.h"
#include "solver/learning/task_space.h"

#include <memory>
#include <vector>

namespace motif::movement {

/// A 3-D position descriptor turned by a constant rotation: x = Rᵀ x_inner, J = Rᵀ J_inner.
class TurnedPositionTask final : public Task {
 public:
  TurnedPositionTask(std::string name, std::shared_ptr<const Task> inner, const Mat3& R);
  const char* kind() const override { return "position"; }

 protected:
  void DoCompute(const Model&, const Data&, const LinkedObjects*, Eigen::Ref<Eigen::VectorXd>,
                 Eigen::Ref<Eigen::MatrixXd>, TaskScratch*) const override;
  void DoJacobianDerivative(const Model&, const Data&, const Motion&, const LinkedObjects*, Eigen::Ref<Eigen::MatrixXd>,
                            TaskScratch&) const override;
  bool DoAddJacobianDerivativeTransposeTimes(const Model&, const Data&, const Motion&, const LinkedObjects*,
                                             const Eigen::Ref<const Eigen::VectorXd>&, double,
                                             Eigen::Ref<Eigen::VectorXd>) const override;

 private:
  std::shared_ptr<const Task> inner_;
  Mat3 R_;
};

/// Polar angles with the azimuth shifted: (θ, φ − shift); J, Error as the inner descriptor's.
class ShiftedPolarTask final : public Task {
 public:
  ShiftedPolarTask(std::string name, std::shared_ptr<const Task> inner, double shift);
  const char* kind() const override { return "polar"; }
  void Error(const Eigen::Ref<const Eigen::VectorXd>& x_target, const Eigen::Ref<const Eigen::VectorXd>& x,
             Eigen::Ref<Eigen::VectorXd> e) const override {
    inner_->Error(x_target, x, e);
  }

 protected:
  void DoCompute(const Model&, const Data&, const LinkedObjects*, Eigen::Ref<Eigen::VectorXd>,
                 Eigen::Ref<Eigen::MatrixXd>, TaskScratch*) const override;
  void DoJacobianDerivative(const Model&, const Data&, const Motion&, const LinkedObjects*, Eigen::Ref<Eigen::MatrixXd>,
                            TaskScratch&) const override;

 private:
  std::shared_ptr<const Task> inner_;
  double shift_;
};

/// The imitated descriptors ("L1_in_L2", and "L1_axis_in_L2" with the polar angles) of `space`
/// with the given heading; L1 = linked slot 0, L2 = slot 1 (or the world if space.l2 is empty).
std::vector<std::shared_ptr<const Task>> ImitatedTasks(const learning::TaskSpace& space, double heading);

}  // namespace motif::movement
