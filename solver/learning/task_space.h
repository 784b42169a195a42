#pragma once
/// Task space of a movement primitive: linked object L1 relative to linked object L2.
///
/// Components of the task value x (dimension d = 3, or 5 with the polar angles):
///
///     x_{0..2} = ₂r₂₁ = R_W2ᵀ (p_W1 − p_W2)        position of L1 in L2's frame (m)
///     x_3      = θ = atan2(√(a_x² + a_y²), a_z)     inclination of L1's axis (rad, [0, π])
///     x_4      = φ = atan2(a_y, a_x)                azimuth of L1's axis (rad, unwrapped)
///
/// with a = R_W2ᵀ R_W1 e_axis the chosen axis of L1 (x, y or z) expressed in L2's frame. If no
/// L2 is named, L2 is the world: positions and angles are in world coordinates.
///
/// Task frames and invariance (paper §IV: "stacking a cylinder on top of another can be
/// described by aligning the cylinders' symmetry axis"). "L2's frame" F above is the task
/// frame of L2, which keeps only what L2's symmetry (declared in the scene) makes meaningful:
///   kNone       R_WF = R_W2: L2's full frame (a box, whose faces matter);
///   kAxial      R_WF = R_W2 · Rz(δ): L2's position and symmetry axis z; the heading δ about
///               that axis is taken from the situation: the direction from L2 to L1 projected
///               on L2's xy plane at the movement's start, δ = atan2(a_y, a_x) with
///               a = R_W2ᵀ (p_W1 − p_W2) at t = 0 (a cup, a cylinder);
///   kSpherical  R_WF = Rz(ψ): L2's position, the world's vertical, and the heading ψ of the
///               horizontal direction from L2 to L1 at the start, ψ = atan2(d_y, d_x),
///               d = p_W1 − p_W2 (a ball).
/// The heading is fixed at the start and then moves with L2 (kAxial) or stays (kSpherical).
/// So L1 starts on the frame's +x side, and neither L2's turn about its axis nor the side L1
/// comes from (the hand that carries it) enters the statistics. If L1 starts within 1 mm of
/// L2's axis the heading is 0. Learning (ProjectDemonstration: t = 0 is the demonstration's
/// first sample), the primitive file ("l2_symmetry"), the optimised movement
/// (solver/movement/movement.h: t = 0 is the movement's start) and the plots of results all
/// use this same frame. φ is unwrapped
/// along time (no 2π jumps). Near the poles (sin θ < kPoleSine) φ is held at the next defined
/// value (the last one after the final defined sample): there it is undefined in theory and,
/// with sensor noise σ on the orientation, has noise σ / sin θ in practice, so a recording
/// of an upright object that is then tipped over gets the tipping direction from the start.
#include "model/scene.h"
#include "solver/learning/demonstrations.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace motif::learning {

/// sin θ below which the azimuth of an axis counts as undefined (≈ 2.9°).
inline constexpr double kPoleSine = 0.05;

/// Symmetry of an object (scene "symmetry", model/scene.h): none, axial about its z, spherical.
using Symmetry = ObjectSymmetry;
/// "none", "axial", "spherical"; and back (InputError naming `where` and the valid names).
const char* SymmetryName(Symmetry symmetry);
Symmetry ParseSymmetry(const std::string& name, const std::string& where);

/// Heading of the task frame (δ for kAxial, ψ for kSpherical, 0 for kNone) from L2's pose and
/// L1's position at the start, and the frame's rotation R_WF for L2's current rotation R_W2.
double TaskFrameHeading(Symmetry symmetry, const Eigen::Isometry3d& X_W2, const Eigen::Vector3d& p_W1);
Eigen::Matrix3d TaskFrameRotation(Symmetry symmetry, const Eigen::Matrix3d& R_W2, double heading);

struct TaskSpace {
  std::string l1;      ///< the moved object (required)
  std::string l2;      ///< reference object; empty: world coordinates
  Symmetry l2_symmetry = Symmetry::kNone;  ///< which task frame of L2 (see above)
  bool polar = false;  ///< also the polar angles (θ, φ) of L1's axis
  int axis = 2;        ///< axis of L1 for the polar angles: 0 x, 1 y, 2 z

  int dim() const { return polar ? 5 : 3; }
  /// Component names: "x", "y", "z" (+ "theta", "phi").
  std::vector<std::string> ComponentNames() const;
  /// "x", "y" or "z" for the axis.
  std::string AxisName() const;
  /// Per component: true for an angle (θ, φ; rad), false for a position (m).
  std::vector<bool> AngleComponents() const;
  /// Per component: true where differences wrap into (−π, π] (φ).
  std::vector<bool> WrappedComponents() const;
};

/// A demonstration in the task space: x.row(i) is the task value at time t[i] (seconds
/// since the demonstration's first sample of L1). x is T×d.
struct TaskTrajectory {
  std::vector<double> t;
  Eigen::MatrixXd x;
  std::string label;  ///< the demonstration's label

  int size() const { return static_cast<int>(t.size()); }
  double duration() const { return t.empty() ? 0.0 : t.back() - t.front(); }
};

/// Projects one demonstration at L1's sample times (L2's pose interpolated there; a single
/// sample of L2 is a static L2). Throws InputError if L1 or L2 has no samples in it, or if L1
/// has fewer than 2 samples.
TaskTrajectory ProjectDemonstration(const Demonstration& demo, const TaskSpace& space, const std::string& source);

/// Projects all demonstrations; with polar angles, each demonstration's φ is shifted by a
/// multiple of 2π so that its mean is within π of the first demonstration's mean.
std::vector<TaskTrajectory> ProjectDemonstrations(const std::vector<Demonstration>& demos, const TaskSpace& space,
                                                  const std::string& source);

/// Largest angle (rad) by which each axis of L1 (x, y, z), expressed in L2's frame (or the
/// world), turns away from its start direction during a demonstration, averaged over demos.
Eigen::Vector3d AxisTravel(const std::vector<Demonstration>& demos, const std::string& l1, const std::string& l2,
                           const std::string& source);

/// Picks the task space automatically: polar angles of the axis of L1 that turns most (the
/// first of z, x, y whose travel is within 10% of the largest: z, the symmetry axis of cups
/// and cylinders, wins ties) if it turns by more than `min_rotation` rad on average, plain
/// position otherwise.
TaskSpace ChooseTaskSpace(const std::vector<Demonstration>& demos, const std::string& l1, const std::string& l2,
                          const std::string& source, double min_rotation = 0.35);

}  // namespace motif::learning
