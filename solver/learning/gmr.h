#pragma once
/// Gaussian mixture regression: the conditional distribution of the task value given time.
///
/// The mixture is over z = (s, x) with s the scalar input (dimension 0, normalised time) and
/// x ∈ R^d the output (dimensions 1..d). Partition each component as
///
///     μ_k = (μ_s, μ_x),   Σ_k = [σ_ss  Σ_sx; Σ_xs  Σ_xx]
///
/// Given s, component k contributes with weight h_k(s) = π_k N(s | μ_s, σ_ss) / Σ_j π_j N(s | ...)
/// the Gaussian N(m_k(s), C_k) with
///
///     m_k(s) = μ_x + Σ_xs (s − μ_s) / σ_ss,    C_k = Σ_xx − Σ_xs Σ_sx / σ_ss.
///
/// The conditional is itself a mixture; GMR returns its moments
///
///     μ(s) = Σ_k h_k m_k(s),    Σ(s) = Σ_k h_k (C_k + m_k mₖᵀ) − μ μᵀ
///
/// (law of total covariance: the second term is the spread of the component means, which is
/// what keeps Σ(s) honest where two components overlap).
#include "solver/learning/gmm.h"

#include <Eigen/Core>

#include <vector>

namespace motif::learning {

/// Conditional mean μ(s) (size d) and covariance Σ(s) (d×d) at input s.
/// Precondition: gmm.dim() ≥ 2.
void Regress(const Gmm& gmm, double s, Eigen::VectorXd& mean, Eigen::MatrixXd& covariance);

struct GmrTrajectory {
  Eigen::MatrixXd mean;                     ///< N×d, row k = μ(s_k)
  std::vector<Eigen::MatrixXd> covariance;  ///< N of d×d
};

/// μ and Σ at each input.
GmrTrajectory Regress(const Gmm& gmm, const std::vector<double>& inputs);

}  // namespace motif::learning
