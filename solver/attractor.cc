#include "solver/attractor.h"

#include "model/error.h"

#include <cmath>

namespace motif {

void Attractor::Resize(int m, const std::vector<AttractorGains>& gains) {
  if (m < 0) throw InputError("attractor: dimension must be >= 0, got " + std::to_string(m));
  if (!(gains.size() == 1 || static_cast<int>(gains.size()) == m || (m == 0 && gains.empty())))
    throw InputError("attractor: expected 1 or " + std::to_string(m) + " gains, got " + std::to_string(gains.size()));
  omega_.resize(m);
  zeta_.resize(m);
  for (int d = 0; d < m; ++d) {
    const AttractorGains& g = gains.size() == 1 ? gains[0] : gains[d];
    if (!(g.omega > 0.0) || !std::isfinite(g.omega))
      throw InputError("attractor: gain omega of dimension " + std::to_string(d) + " must be > 0, got " +
                       std::to_string(g.omega));
    if (!(g.zeta >= 0.0) || !std::isfinite(g.zeta))
      throw InputError("attractor: gain zeta of dimension " + std::to_string(d) + " must be >= 0, got " +
                       std::to_string(g.zeta));
    omega_[d] = g.omega;
    zeta_[d] = g.zeta;
  }
  r_.setZero(m);
  v_.setZero(m);
  a_.setZero(m);
  hold_.setZero(m);
  times_.clear();
  given_.resize(m, 0);
  targets_.resize(m, 0);
  source_.resize(m, 0);
  time_ = 0.0;
  last_active_ = -1;
}

void Attractor::Reset(const Eigen::Ref<const Eigen::VectorXd>& r, const Eigen::Ref<const Eigen::VectorXd>& v) {
  const int m = dim();
  if (r.size() != m || (v.size() != 0 && v.size() != m))
    throw InputError("attractor reset: expected reference and velocity of size " + std::to_string(m) + ", got " +
                     std::to_string(r.size()) + " and " + std::to_string(v.size()));
  if (!r.allFinite() || !v.allFinite()) throw InputError("attractor reset: reference or velocity is not finite");
  r_ = r;
  if (v.size() == 0)
    v_.setZero();
  else
    v_ = v;
  hold_ = r_;
  time_ = 0.0;
  Resolve();
}

void Attractor::ResetRows(int first, int count, const Eigen::Ref<const Eigen::VectorXd>& r,
                          const Eigen::Ref<const Eigen::VectorXd>& v) {
  if (first < 0 || count < 0 || first + count > dim() || r.size() != count || v.size() != count)
    throw InputError("attractor: rows [" + std::to_string(first) + ", " + std::to_string(first + count) +
                     ") with values of size " + std::to_string(r.size()) + " and " + std::to_string(v.size()) +
                     " do not fit dimension " + std::to_string(dim()));
  if (!r.allFinite() || !v.allFinite()) throw InputError("attractor: reference or velocity is not finite");
  r_.segment(first, count) = r;
  v_.segment(first, count) = v;
  hold_.segment(first, count) = r;
  Resolve();
}

void Attractor::SetViaPoints(const std::vector<ViaPoint>& via_points, const Eigen::Ref<const Eigen::VectorXd>& hold) {
  const int m = dim(), K = static_cast<int>(via_points.size());
  if (hold.size() != m || !hold.allFinite())
    throw InputError("via-points: expected a finite hold value of size " + std::to_string(m) + ", got size " +
                     std::to_string(hold.size()));
  std::vector<double> times(K);
  Eigen::MatrixXd given(m, K);
  Eigen::MatrixXi source(m, K);
  for (int k = 0; k < K; ++k) {
    const ViaPoint& p = via_points[k];
    const std::string name = "via-point " + std::to_string(k);
    if (!std::isfinite(p.time) || p.time <= 0.0 || (k > 0 && p.time <= via_points[k - 1].time))
      throw InputError(name + ": time must be finite, > 0 and greater than the previous via-point's, got " +
                       std::to_string(p.time));
    if (p.target.size() != m)
      throw InputError(name + ": expected a target of size " + std::to_string(m) + ", got " +
                       std::to_string(p.target.size()));
    if (!p.specified.empty() && static_cast<int>(p.specified.size()) != m)
      throw InputError(name + ": expected 'specified' of size " + std::to_string(m) + " (or empty), got " +
                       std::to_string(p.specified.size()));
    times[k] = p.time;
    for (int d = 0; d < m; ++d) {
      const bool given_here = p.specified.empty() || p.specified[d];
      if (given_here && !std::isfinite(p.target[d]))
        throw InputError(name + ": target component " + std::to_string(d) + " is not finite");
      given(d, k) = given_here ? p.target[d] : 0.0;
      source(d, k) = given_here ? k : (k > 0 ? source(d, k - 1) : -1);
    }
  }
  times_ = std::move(times);
  given_ = std::move(given);
  source_ = std::move(source);
  targets_.resize(m, K);
  hold_ = hold;
  time_ = 0.0;
  Resolve();
}

void Attractor::SetTargets(const Eigen::Ref<const Eigen::MatrixXd>& targets) {
  if (targets.rows() != given_.rows() || targets.cols() != given_.cols())
    throw InputError("attractor targets: expected " + std::to_string(given_.rows()) + "x" +
                     std::to_string(given_.cols()) + ", got " + std::to_string(targets.rows()) + "x" +
                     std::to_string(targets.cols()));
  for (int k = 0; k < given_.cols(); ++k)
    for (int d = 0; d < given_.rows(); ++d)
      if (source_(d, k) == k) {
        if (!std::isfinite(targets(d, k)))
          throw InputError("attractor targets: via-point " + std::to_string(k) + " component " + std::to_string(d) +
                           " is not finite");
        given_(d, k) = targets(d, k);
      }
  Resolve();
}

void Attractor::Resolve() {
  for (int k = 0; k < given_.cols(); ++k)
    for (int d = 0; d < given_.rows(); ++d) {
      const int s = source_(d, k);
      targets_(d, k) = s < 0 ? hold_[d] : given_(d, s);
    }
  last_active_ = ActiveViaPoint(time_);
  if (last_active_ < 0)
    a_ = hold_;
  else
    a_ = targets_.col(last_active_);
}

int Attractor::ActiveViaPoint(double t) const {
  const int K = num_via_points();
  if (K == 0) return -1;
  // 1 ns tolerance: a via-point time meant as a multiple of dt must not depend on rounding.
  for (int k = 0; k < K; ++k)
    if (t < times_[k] - 1e-9) return k;
  return K - 1;
}

void Attractor::Step(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) throw InputError("attractor step: dt must be > 0, got " + std::to_string(dt));
  const int m = dim();
  last_active_ = ActiveViaPoint(time_);
  if (last_active_ < 0)
    a_ = hold_;
  else
    a_ = targets_.col(last_active_);
  for (int d = 0; d < m; ++d) {
    const double w = omega_[d], z = zeta_[d];
    if (w * dt > 0.5 || 2.0 * z * w * dt >= 1.0)
      throw InputError("attractor step: dt = " + std::to_string(dt) + " is too large for omega = " +
                       std::to_string(w) + ", zeta = " + std::to_string(z) +
                       " (need omega*dt <= 0.5 and 2*zeta*omega*dt < 1)");
    v_[d] += dt * (w * w * (a_[d] - r_[d]) - 2.0 * z * w * v_[d]);
    r_[d] += dt * v_[d];
  }
  time_ += dt;
}

void AttractorAdjoint(const Eigen::VectorXd& omega, const Eigen::VectorXd& zeta, double dt,
                      const std::vector<int>& active, const Eigen::MatrixXi& sources,
                      const Eigen::Ref<const Eigen::MatrixXd>& dC_dr, Eigen::Ref<Eigen::MatrixXd> dC_dtargets) {
  const int m = static_cast<int>(omega.size());
  const int T = static_cast<int>(active.size());
  const int K = static_cast<int>(sources.cols());
  if (zeta.size() != m || sources.rows() != m || dC_dr.rows() != m || dC_dr.cols() != T + 1 ||
      dC_dtargets.rows() != m || dC_dtargets.cols() != K)
    throw InputError("attractor adjoint: sizes do not match (m = " + std::to_string(m) +
                     ", T = " + std::to_string(T) + ", K = " + std::to_string(K) + ")");
  if (!(dt > 0.0)) throw InputError("attractor adjoint: dt must be > 0");
  dC_dtargets.setZero();
  for (int d = 0; d < m; ++d) {
    const double w2 = omega[d] * omega[d];
    const double c = 1.0 - 2.0 * zeta[d] * omega[d] * dt;
    // P_r, P_v: total derivative of C with respect to r_{t+1}, v_{t+1}.
    double Pr = dC_dr(d, T), Pv = 0.0;
    for (int t = T - 1; t >= 0; --t) {
      const int k = active[t];
      if (k >= 0) {
        if (k >= K) throw InputError("attractor adjoint: active via-point index out of range");
        const int s = sources(d, k);
        if (s >= 0) dC_dtargets(d, s) += dt * dt * w2 * Pr + dt * w2 * Pv;
      }
      const double Pr_t = dC_dr(d, t) + (1.0 - dt * dt * w2) * Pr - dt * w2 * Pv;
      const double Pv_t = dt * c * Pr + c * Pv;
      Pr = Pr_t;
      Pv = Pv_t;
    }
  }
}

}  // namespace motif
