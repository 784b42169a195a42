#include "solver/learning/gmr.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace motif::learning {

void Regress(const Gmm& gmm, double s, Eigen::VectorXd& mean, Eigen::MatrixXd& covariance) {
  const int K = gmm.components();
  const int d = gmm.dim() - 1;
  if (d < 1) throw std::invalid_argument("Regress: the mixture needs an input and at least one output dimension");
  // Responsibilities of the components for s, in log space for robustness far from all μ_s.
  Eigen::VectorXd log_h(K);
  for (int k = 0; k < K; ++k) {
    const double var = std::max(gmm.covariances[k](0, 0), 1e-300);
    const double e = s - gmm.means[k][0];
    log_h[k] = std::log(std::max(gmm.weights[k], 1e-300)) - 0.5 * (std::log(var) + e * e / var);
  }
  const double top = log_h.maxCoeff();
  Eigen::VectorXd h = (log_h.array() - top).exp();
  h /= h.sum();

  // Two passes (means first, then spread about μ) avoid cancellation in m mᵀ − μ μᵀ.
  Eigen::MatrixXd m(d, K);
  mean = Eigen::VectorXd::Zero(d);
  for (int k = 0; k < K; ++k) {
    const Eigen::MatrixXd& S = gmm.covariances[k];
    const double var = std::max(S(0, 0), 1e-300);
    m.col(k) = gmm.means[k].tail(d) + S.block(1, 0, d, 1) * ((s - gmm.means[k][0]) / var);
    mean += h[k] * m.col(k);
  }
  covariance = Eigen::MatrixXd::Zero(d, d);
  for (int k = 0; k < K; ++k) {
    const Eigen::MatrixXd& S = gmm.covariances[k];
    const double var = std::max(S(0, 0), 1e-300);
    const auto sx = S.block(1, 0, d, 1);
    const Eigen::VectorXd e = m.col(k) - mean;
    covariance += h[k] * (S.block(1, 1, d, d) - sx * sx.transpose() / var + e * e.transpose());
  }
  covariance = 0.5 * (covariance + covariance.transpose());
}

GmrTrajectory Regress(const Gmm& gmm, const std::vector<double>& inputs) {
  GmrTrajectory out;
  const int d = gmm.dim() - 1;
  out.mean.resize(static_cast<Eigen::Index>(inputs.size()), d);
  out.covariance.resize(inputs.size());
  Eigen::VectorXd mu;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    Regress(gmm, inputs[i], mu, out.covariance[i]);
    out.mean.row(static_cast<Eigen::Index>(i)) = mu.transpose();
  }
  return out;
}

}  // namespace motif::learning
