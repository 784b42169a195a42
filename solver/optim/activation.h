#pragma once
/// Activations: the scalar functions a cost term applies to its residual (cost = activation ∘
/// residual, residual.h). Every cost of the optimiser and of the controller's null space is one
/// of these applied to one residual, so each formula is written once, here.
///
///   WeightedQuadratic   a(r) = rᵀ P r,          ∂a/∂r = 2 P r,        ∂²a/∂r² = 2 P
///                       (P symmetric positive semi-definite; as a sum of squares
///                        a = |Lᵀ r|² for P = L Lᵀ)
///   CubicBarrier        b(u) = (1 − u)³ for u < 1, 0 for u ≥ 1, per component
///                       b′(u) = −3 (1 − u)²,   b″(u) = 6 (1 − u)
///                       zero beyond u = 1 (the margin), C² there (b = b′ = b″ = 0 at u = 1),
///                       b(0) = 1, and it keeps growing for u < 0 (b(−1) = 8). As a square,
///                       b = ρ² with ρ(u) = (1 − u)^{3/2}, ρ′(u) = −(3/2)(1 − u)^{1/2}: the
///                       form a Gauss–Newton model uses.
///
/// The barrier acts on a normalised residual u: u = d/d_s for a distance d with safety margin
/// d_s (collision proximity), u = (q − q_lo)/m for a joint at distance m from its limit band.
/// A residual in its own units is mapped with `BarrierOfScaled(r, margin)`:
///   h(r) = b(r/margin),  h′(r) = b′(r/margin)/margin,  h″(r) = b″(r/margin)/margin².
#include <cmath>

namespace motif::opt {

/// Value and first two derivatives of a scalar activation at one point.
struct ScalarActivation {
  double value = 0.0;
  double d1 = 0.0;  ///< first derivative
  double d2 = 0.0;  ///< second derivative
};

/// The cubic barrier as a function of the depth s = 1 − u into the margin: s³ for s > 0, with
/// its derivatives in s (3s², 6s). The only place the formula is written.
inline ScalarActivation CubicBarrierOfDepth(double s) {
  if (!(s > 0.0)) return {};
  return {s * s * s, 3.0 * s * s, 6.0 * s};
}

/// The cubic barrier b(u) of the header, derivatives in u.
inline ScalarActivation CubicBarrier(double u) {
  const ScalarActivation s = CubicBarrierOfDepth(1.0 - u);
  return {s.value, -s.d1, s.d2};
}

/// h(r) = b(r / margin) with its derivatives in r (margin > 0).
inline ScalarActivation BarrierOfScaled(double r, double margin) {
  ScalarActivation s = CubicBarrier(r / margin);
  s.d1 /= margin;
  s.d2 /= margin * margin;
  return s;
}

/// Square root of the barrier for a Gauss–Newton model: ρ(u) = (1 − u)^{3/2} for u < 1, else 0,
/// with ρ′(u) (so b = ρ², b′ = 2ρρ′).
struct BarrierRoot {
  double rho = 0.0;
  double d1 = 0.0;
};
inline BarrierRoot CubicBarrierRoot(double u) {
  if (!(u < 1.0)) return {};
  const double s = std::sqrt(1.0 - u);
  return {(1.0 - u) * s, -1.5 * s};
}

}  // namespace motif::opt
