#pragma once
/// Sequential linear attractor: the task reference r(t) driven by via-points (paper §II-B,
/// DESIGN.md "Sequential attractor primitives").
///
/// Per task dimension d (m dimensions in all), a second-order linear system pulled towards the
/// target a(t) of the via-point active at time t, integrated with semi-implicit Euler:
///
///     v_{t+1} = v_t + Δt (ω_d² (a_t − r_t) − 2 ζ_d ω_d v_t)
///     r_{t+1} = r_t + Δt v_{t+1}
///
/// ζ = 1 (critically damped, the default) reaches the target without overshoot. The discrete
/// system (ζ = 1) has real eigenvalues in (0, 1) for ω Δt < 0.5; Step throws InputError unless
/// ω Δt ≤ 0.5 and 2 ζ ω Δt < 1.
///
/// Via-points: K targets x_1 … x_K (each of size m) with times t_1 < … < t_K, counted from the
/// moment they are set. Via-point k is the attractor target on [t_{k−1}, t_k) (t_0 = 0); the
/// last one stays active after t_K. A component may be left unspecified: it then holds the
/// previous via-point's value for that component, and for the first via-point the value the
/// descriptor has when the via-points are set (its current value: no jump).
///
/// The reference is linear in the via-point targets, so the gradient of a cost with respect to
/// them is one reverse pass over the recursion (AttractorAdjoint below).
#include <Eigen/Core>

#include <string>
#include <vector>

namespace motif {

/// Gains of one attractor dimension: natural frequency ω (rad/s) and damping ratio ζ.
struct AttractorGains {
  double omega = 6.0;
  double zeta = 1.0;  ///< 1: critically damped
};

/// A via-point: a time (s, from the moment the via-points are set) and a target for every task
/// dimension. `specified` (size m, or empty for all) marks the components that are given;
/// the others hold the previous via-point's value (see the header comment).
struct ViaPoint {
  double time = 0.0;
  Eigen::VectorXd target;
  std::vector<bool> specified;  ///< empty: every component specified
};

class Attractor {
 public:
  Attractor() = default;
  /// m dimensions with the given gains (size m, or size 1 for all). Throws InputError for
  /// ω ≤ 0, ζ < 0 or a size mismatch.
  void Resize(int m, const std::vector<AttractorGains>& gains);

  int dim() const { return static_cast<int>(r_.size()); }

  /// Puts the reference at r (size m) with velocity v (size m, or empty for zero) and the
  /// time to 0. The via-points are kept; their unspecified components are re-resolved to r.
  void Reset(const Eigen::Ref<const Eigen::VectorXd>& r, const Eigen::Ref<const Eigen::VectorXd>& v);

  /// Puts rows [first, first + count) of the reference at r with velocity v (both of size
  /// count), and their hold value at r (unspecified via-point components re-resolved), keeping
  /// the time, the other rows and the via-points: a task re-bound to another object starts
  /// from its new value. Throws InputError for a bad range or sizes. No allocation.
  void ResetRows(int first, int count, const Eigen::Ref<const Eigen::VectorXd>& r,
                 const Eigen::Ref<const Eigen::VectorXd>& v);

  /// Sets the via-points (times from now, strictly increasing, finite targets of size m) and
  /// resets the time to 0, keeping the reference and its velocity. Unspecified components of
  /// the first via-point take `hold` (size m: the descriptors' current values). An empty list
  /// holds `hold`. Throws InputError naming the via-point.
  void SetViaPoints(const std::vector<ViaPoint>& via_points, const Eigen::Ref<const Eigen::VectorXd>& hold);
  /// Replaces the targets of the via-points already set (m × K, same K), keeping times and
  /// the specified masks; unspecified entries of `targets` are ignored. No allocation.
  void SetTargets(const Eigen::Ref<const Eigen::MatrixXd>& targets);

  /// One step of length dt from the current time: a_t = target(time), then the recursion
  /// above. Throws InputError for dt ≤ 0 or a dt too large for the gains (header). No allocation.
  void Step(double dt);

  double time() const { return time_; }
  const Eigen::VectorXd& reference() const { return r_; }
  const Eigen::VectorXd& velocity() const { return v_; }
  /// Target a_t used by the last Step (before the first Step: the one active at time 0).
  const Eigen::VectorXd& target() const { return a_; }
  /// Index of the via-point active at time t (−1 if there are none).
  int ActiveViaPoint(double t) const;
  /// Index of the via-point used by the last Step (−1 if none).
  int last_active() const { return last_active_; }

  int num_via_points() const { return static_cast<int>(times_.size()); }
  const std::vector<double>& times() const { return times_; }
  /// Resolved targets (m × K): unspecified components filled in.
  const Eigen::MatrixXd& resolved_targets() const { return targets_; }
  /// source(d, k): the via-point whose specified value component d of via-point k uses, or
  /// −1 if it is the hold value.
  const Eigen::MatrixXi& sources() const { return source_; }
  const Eigen::VectorXd& omega() const { return omega_; }
  const Eigen::VectorXd& zeta() const { return zeta_; }

 private:
  void Resolve();

  Eigen::VectorXd omega_, zeta_;
  Eigen::VectorXd r_, v_, a_;
  Eigen::VectorXd hold_;       // value of components never specified
  std::vector<double> times_;
  Eigen::MatrixXd given_;      // m × K as given (unspecified entries meaningless)
  Eigen::MatrixXd targets_;    // m × K resolved
  Eigen::MatrixXi source_;     // m × K
  double time_ = 0.0;
  int last_active_ = -1;
};

/// Reverse pass over the attractor recursion of a rollout of T steps with step dt.
/// Inputs: the gains (size m), `active` (T entries: via-point used by step t, from
/// Attractor::last_active), `sources` (Attractor::sources), and dC_dr (m × (T+1)): the
/// gradient of a cost C with respect to r_t, t = 0 … T (column 0 is ignored: r_0 does not
/// depend on the via-points). Output: dC_dtargets (m × K), the gradient with respect to the
/// specified via-point targets (entries of unspecified components are 0; their influence is
/// credited to the via-point they copy). Throws InputError on size mismatches.
void AttractorAdjoint(const Eigen::VectorXd& omega, const Eigen::VectorXd& zeta, double dt,
                      const std::vector<int>& active, const Eigen::MatrixXi& sources,
                      const Eigen::Ref<const Eigen::MatrixXd>& dC_dr, Eigen::Ref<Eigen::MatrixXd> dC_dtargets);

}  // namespace motif
