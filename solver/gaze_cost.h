#pragma once
/// Gaze in the null space: a secondary cost (secondary_cost.h) that turns the head towards a
/// target body without taking part in the task stack, so the hands' tasks are not disturbed.
///
/// With x(q) = (yaw, pitch) the direction of the target T in the camera body C (GazeTask,
/// model/tasks.h: x = 0 when C's +x axis points at T) and J_x its Jacobian,
///
///     H = w ε² (√(1 + |x|²/ε²) − 1)        (pseudo-Huber: ½ w |x|² near 0, w ε |x| far away)
///     g = w x / √(1 + |x|²/ε²) · J_x        restricted to the head coordinates
///
/// The gradient is the partial gradient of H with respect to the head coordinates only (the
/// others held): the gaze moves the head joints and nothing else. Its size is bounded by
/// w ε |J_x|, so the null-space step it asks for (ik.h: α Δt W⁻¹ g) stays a bounded head speed
/// and never triggers the IK's velocity scaling of the whole step. The head coordinates are
/// the moving joints above the camera that are not above any of the given `keep` bodies (the
/// hands' grasp frames): for the bundled humanoid head_pan and head_tilt, for Baxter head_pan.
/// Target 0 (none) switches the cost off (H = 0, no gradient).
#include "model/tasks.h"
#include "solver/secondary_cost.h"

#include <memory>
#include <vector>

namespace motif {

class GazeCost final : public SecondaryCost {
 public:
  /// `camera`: a robot body; `keep`: bodies whose ancestors the gaze must not move; weight w ≥ 0
  /// (1/s at the IK's null-space gain 1: the head's rate of turn per rad of gaze error near 0),
  /// saturation ε > 0 (rad). Throws InputError for a bad body or parameter.
  GazeCost(const Model& model, int camera, const std::vector<int>& keep, double weight = 5.0, double saturation = 0.2);
  const char* name() const override { return "gaze"; }
  std::unique_ptr<SecondaryCost> Clone() const override { return std::make_unique<GazeCost>(*this); }

  /// The body to look at (0: none). Throws InputError for an index out of range.
  void set_target(int body);
  int target() const { return target_; }
  /// The head coordinates the cost moves (empty: the robot has none; the cost does nothing).
  const std::vector<int>& head_coordinates() const { return head_; }
  /// The head coordinates of a camera on `model` (as in the header), for callers that need them
  /// without the cost.
  static std::vector<int> HeadCoordinates(const Model& model, int camera, const std::vector<int>& keep);

 protected:
  double DoEvaluate(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> gradient) override;

 private:
  int camera_ = 0, target_ = 0;
  std::vector<int> keep_, head_;
  double weight_ = 5.0, eps_ = 0.2;
  std::shared_ptr<const GazeTask> task_;  // camera → target (immutable, shared by clones)
  Eigen::VectorXd x_;
  Eigen::MatrixXd J_;
  TaskScratch scratch_;
};

}  // namespace motif
