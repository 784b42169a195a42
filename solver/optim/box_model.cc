#include "solver/optim/box_model.h"

#include <algorithm>

namespace motif::opt {

bool BoxModelStep::Compute(const Eigen::VectorXd& x, const Eigen::VectorXd& g, const Eigen::MatrixXd& B,
                           const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, double mu, double floor,
                           Eigen::VectorXd& p) {
  const int n = static_cast<int>(x.size());
  fixed_.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    const bool at_lo = x[i] <= lo[i] && g[i] > 0, at_hi = x[i] >= hi[i] && g[i] < 0;
    if (at_lo || at_hi) fixed_[i] = 1;
  }
  p.setZero(n);
  for (int round = 0; round <= n; ++round) {
    free_.clear();
    for (int i = 0; i < n; ++i)
      if (!fixed_[i]) free_.push_back(i);
    const int nf = static_cast<int>(free_.size());
    if (nf == 0) return true;
    M_.resize(nf, nf);
    rhs_.resize(nf);
    for (int a = 0; a < nf; ++a) {
      rhs_[a] = -g[free_[a]];
      for (int i = 0; i < n; ++i)
        if (fixed_[i]) rhs_[a] -= B(free_[a], i) * p[i];
      for (int b = 0; b < nf; ++b) M_(a, b) = B(free_[a], free_[b]);
      M_(a, a) += mu * std::max(B(free_[a], free_[a]), floor);
    }
    llt_.compute(M_);
    if (llt_.info() != Eigen::Success) return false;
    pf_ = llt_.solve(rhs_);
    bool clipped = false;
    for (int a = 0; a < nf; ++a) {
      const int i = free_[a];
      if (x[i] + pf_[a] > hi[i]) {
        p[i] = hi[i] - x[i];
        fixed_[i] = clipped = true;
      } else if (x[i] + pf_[a] < lo[i]) {
        p[i] = lo[i] - x[i];
        fixed_[i] = clipped = true;
      }
    }
    if (!clipped) {
      for (int a = 0; a < nf; ++a) p[free_[a]] = pf_[a];
      return true;
    }
  }
  return true;
}

double BoxModelStep::PredictedDecrease(const Eigen::VectorXd& g, const Eigen::MatrixXd& B, const Eigen::VectorXd& p) {
  return -(g.dot(p) + 0.5 * p.dot(B * p));
}

}  // namespace motif::opt
