#pragma once
/// Synthetic tutor: human-like demonstrations of stacking and rotating, with known statistics.
///
/// The tutor moves L1 relative to L2 (which stays where it was put). In L2's frame, with phase
/// s ∈ [0, 1] and the minimum-jerk blend mj(u) = 10u³ − 15u⁴ + 6u⁵ (u clamped into [0, 1]):
///
///     h(s) = mj((s − 0.15) / 0.7)                horizontal progress (starts late, ends early)
///     v(s) = mj(s)                               vertical progress from start to goal height
///     l(s) = mj(s / 0.35) − mj((s − 0.65) / 0.35) lift plateau: up first, down last
///     e(s) = sin²(πs)                            envelope of the free mid-course variation
///
///     x_c(s) = (x0_c + δ0_c)(1 − h) + (xg_c + δg_c) h + δv_c e     c ∈ {x, y}
///     z(s)   = z0 (1 − v) + zg v + (H + δH) l
///
/// so every speed profile is a sum of bell-shaped minimum-jerk profiles: lift, carry, lower.
/// Per demonstration the tutor draws independent Gaussians: δ0 = R_W2ᵀ(ε1 − ε2), the random
/// start positions ε1, ε2 ~ N(0, start_sigma² I) (horizontal, world) of L1 and L2; δg ~
/// N(0, goal_sigma²) per horizontal axis (placement); δv = n·N(0, via_sigma²) +
/// c·N(0, (via_along·via_sigma)²) with c the horizontal carry direction and n ⊥ c (mostly a
/// sideways detour: a detour along the path looks like a timing difference, which DTW takes
/// out); δH ~ N(0, lift_sigma²). Variation is thus small at grasp and placement and large in
/// between.
///
/// Orientation of L1 in L2's frame: stack keeps L1 upright, R_21 = Rz(ψ0 + δψ) (random start
/// yaw δψ ~ N(0, yaw_sigma²)). Rotate tips L1 over onto its side while carrying it:
///
///     R_21(s) = Rz(φ(s)) Ry(β(s)) Rz(−φ(s)) Rz(ψ0 + δψ),
///     β(s) = (π/2 + δβ e(s)) h(s),   φ(s) = φ_tip + δφ + δφv e(s)
///
/// so L1's z axis in L2's frame has the polar angles θ = β(s), φ = φ(s) exactly (δβ ~
/// N(0, tip_sigma²), δφ ~ N(0, tip_direction_sigma²), δφv ~ N(0, tip_via_sigma²)).
///
/// Timing: duration T ~ duration · (1 + N(0, duration_spread²)) (clamped to ±40%), and a time
/// warp s = u + a sin(πu)/π of the normalised time u = t/T, a ~ U(−warp, warp) (monotone for
/// |a| < 1). Samples at `rate` Hz; both objects are observed at every sample with sensor noise:
/// position + N(0, noise² I), orientation q ⊗ exp(ω/2), ω ~ N(0, rotation_noise² I).
///
/// Ground truth: all deviations enter linearly, so the task value at phase s is Gaussian with
/// TrueMean(s) (the path with every δ = 0) and TrueCovariance(s) = Σ_j shape_j(s)² Cov(δ_j) plus
/// the sensor noise seen in the task space (2·noise² + ⅔ rotation_noise² |x|² per position
/// axis, from both objects' position noise and L2's orientation noise acting on the lever
/// |x|; 2·rotation_noise² for θ and 2·rotation_noise² / sin²θ for φ, capped where sin θ <
/// kPoleSine). The phase itself is known per sample (Generate's `phase` output).
#include "model/scene.h"
#include "solver/learning/demonstrations.h"
#include "solver/learning/task_space.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace motif::learning {

enum class TutorTask { kStack, kRotate };
/// "stack" | "rotate"; throws InputError naming `option` otherwise.
TutorTask ParseTutorTask(const std::string& text, const std::string& option);
const char* TutorTaskName(TutorTask task);

struct TutorOptions {
  TutorTask task = TutorTask::kStack;
  int count = 10;                   ///< demonstrations
  std::uint32_t seed = 1;
  double rate = 100.0;              ///< Hz
  double duration = 3.0;            ///< s, nominal movement duration
  double duration_spread = 0.1;     ///< relative σ of the duration
  double warp = 0.3;                ///< bound of the time-warp coefficient a
  double start_sigma = 0.005;       ///< m, random start position of each object (horizontal)
  double goal_sigma = 0.002;        ///< m, placement spread (horizontal)
  double via_sigma = 0.03;          ///< m, mid-course spread sideways (horizontal, ⊥ carry direction)
  double via_along = 0.3;           ///< mid-course spread along the carry direction, × via_sigma
  double lift = -1.0;               ///< m, lift height H above the straight line (< 0: 0.1 stack, 0.06 rotate)
  double lift_sigma = 0.015;        ///< m
  double yaw_sigma = 0.1;           ///< rad, random start yaw of L1
  double tip_sigma = 0.15;          ///< rad, mid-course spread of the tipping angle (rotate)
  double tip_direction_sigma = 0.03;  ///< rad, spread of the direction L1 ends up lying in (rotate)
  double tip_via_sigma = 0.15;      ///< rad, mid-course spread of that direction (rotate)
  double noise = 0.0005;            ///< m, sensor noise per position coordinate
  double rotation_noise = 0.002;    ///< rad, sensor noise per rotation axis
  /// One continuous recording instead of separate demonstrations: each movement framed by
  /// `rest` seconds of standing still, and a gap of `gap` seconds without samples between
  /// movements (the tutor puts the objects back out of view). No demo column in the output.
  bool continuous = false;
  double rest = 0.5;
  double gap = 1.0;
};

/// The tutor's view of the scene: nominal poses and where L1 goes, in L2's frame.
struct TutorSetup {
  std::string l1, l2;
  Eigen::Isometry3d X_W1 = Eigen::Isometry3d::Identity();  ///< nominal start pose of L1
  Eigen::Isometry3d X_W2 = Eigen::Isometry3d::Identity();  ///< nominal pose of L2
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();          ///< p_21 at the end (m)
  double tip_direction = 0.0;                              ///< φ_tip (rotate), rad in L2's frame
};

/// Derives the setup from a scene. Stack: L1's bottom onto L2's top, centred. Rotate: L1 lies
/// on its side beside L2, on the side facing L1's start, parallel to L2's other horizontal axis,
/// 2 cm from it, and tips towards that axis' positive direction. Heights and widths come from
/// the bounding boxes of the objects' shapes. Throws InputError naming an unknown object
/// (message lists the scene's objects) or an empty name.
TutorSetup SetupFromScene(const Scene& scene, const std::string& l1, const std::string& l2, TutorTask task);

class Tutor {
 public:
  /// Throws InputError for count < 1, rate ≤ 0, duration ≤ 0, negative spreads or warp ≥ 1.
  Tutor(TutorSetup setup, TutorOptions options);

  /// The demonstrations (deterministic for options.seed). `phase` (optional) receives, per
  /// demonstration (or per movement of a continuous recording), the true phase s of each of
  /// L1's samples of the movement.
  DemonstrationSet Generate(std::vector<std::vector<double>>* phase = nullptr) const;

  /// Task space the statistics are expressed in: L1 in L2, plus the polar angles of L1's z
  /// axis for rotate.
  TaskSpace task_space() const;
  /// Ground-truth mean and covariance of the task value at phase s ∈ [0, 1] (d, d×d).
  Eigen::VectorXd TrueMean(double s) const;
  Eigen::MatrixXd TrueCovariance(double s) const;

  const TutorSetup& setup() const { return setup_; }
  const TutorOptions& options() const { return options_; }

 private:
  TutorSetup setup_;
  TutorOptions options_;
  Eigen::Vector2d CarryDirection() const;  // unit, horizontal, start → goal in L2's frame
  Eigen::Matrix2d ViaCovariance() const;   // Cov(δv)
  double lift_ = 0.0;
  double yaw0_ = 0.0;  // nominal yaw ψ0 of L1 in L2's frame
};

}  // namespace motif::learning
