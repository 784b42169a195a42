#pragma once
/// Gaussian mixture models fitted by expectation–maximisation.
///
/// A mixture of K Gaussians in R^D:
///
///     p(x) = Σ_k π_k N(x | μ_k, Σ_k),   Σ_k π_k = 1,   N(x | μ, Σ) = exp(−½ (x−μ)ᵀ Σ⁻¹ (x−μ)) / √((2π)^D |Σ|)
///
/// FitGmm runs EM from a seeded k-means++ start (Lloyd iterations on the data scaled to unit
/// variance per dimension, then one M-step on the hard assignment). Covariances are
/// regularised by a prior on each Σ_k, p(Σ_k) ∝ exp(−½ tr(Ψ Σ_k⁻¹)) with
/// Ψ = regularization · diag(variance of the data per dimension) (+1e-12 for a constant
/// dimension). The M-step is then the maximum a posteriori update
///
///     N_k = Σ_i r_ik,  π_k = N_k / n,  μ_k = Σ_i r_ik x_i / N_k,
///     Σ_k = Σ_i r_ik (x_i − μ_k)(x_i − μ_k)ᵀ / N_k + Ψ / N_k
///
/// (responsibilities r_ik = π_k N(x_i|μ_k,Σ_k) / p(x_i)), so that every Σ_k stays positive
/// definite and EM never decreases the objective it maximises:
///
///     F = Σ_i log p(x_i) − ½ Σ_k tr(Ψ Σ_k⁻¹)       (the penalised log-likelihood)
///
/// The plain log-likelihood L = Σ_i log p(x_i) is reported beside it. Model selection by the
/// Bayesian information criterion BIC = −2 L + P ln n, with P = (K−1) + K·D + K·D(D+1)/2
/// free parameters.
#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <vector>

namespace motif::learning {

struct Gmm {
  Eigen::VectorXd weights;                   ///< π, size K
  std::vector<Eigen::VectorXd> means;        ///< μ_k, each size D
  std::vector<Eigen::MatrixXd> covariances;  ///< Σ_k, each D×D symmetric positive definite

  int components() const { return static_cast<int>(weights.size()); }
  int dim() const { return means.empty() ? 0 : static_cast<int>(means.front().size()); }
};

struct GmmOptions {
  int max_iterations = 300;
  /// Stop when the objective F grows by less than tolerance · n between iterations.
  double tolerance = 1e-6;
  double regularization = 1e-3;  ///< Ψ scale (see above), ≥ 0
  std::uint32_t seed = 1;        ///< seed of the k-means++ start
  int kmeans_iterations = 20;
  /// Per-dimension factors applied to the standardised data for the k-means++ start only
  /// (size D; empty: all 1). A larger factor on a dimension spreads the initial components
  /// more evenly along it.
  Eigen::VectorXd kmeans_scale;
};

struct GmmFit {
  Gmm gmm;
  std::vector<double> objective;       ///< F after each E-step (index 0: the k-means start)
  std::vector<double> log_likelihood;  ///< L at the same points
  int iterations = 0;                  ///< EM iterations run
  bool converged = false;              ///< tolerance reached before max_iterations
  double bic = 0.0;                    ///< of the final model, from the final L
};

/// Fits K components to the rows of `data` (n×D, n ≥ K, finite). Deterministic for a seed.
/// Throws std::invalid_argument for K < 1 or n < K.
GmmFit FitGmm(const Eigen::MatrixXd& data, int components, const GmmOptions& options = {});

struct GmmSelection {
  GmmFit best;              ///< full fit (options.max_iterations) at the K of smallest BIC
  std::vector<int> tried;   ///< component counts tried, in order
  std::vector<double> bic;  ///< their BIC (from the search fits)
};

/// Chooses K in [min_components, max_components] (capped at n) by BIC. Every candidate is fitted
/// with at most `search_iterations` EM iterations (enough to rank them; EM's late iterations
/// change the BIC little), visiting a geometric ladder of K (ratio ≈ 1.5, both ends included)
/// and then bisecting the gaps next to the best K until its neighbours are tried; the winner
/// is refitted with options.max_iterations. About 2·log₁.₅(max/min) fits instead of max − min.
GmmSelection SelectGmm(const Eigen::MatrixXd& data, int min_components, int max_components,
                       const GmmOptions& options = {}, int search_iterations = 25);

/// log p(x) of each row of `data` (n×D) → size n.
Eigen::VectorXd LogDensity(const Gmm& gmm, const Eigen::MatrixXd& data);
/// Σ_i log p(x_i).
double LogLikelihood(const Gmm& gmm, const Eigen::MatrixXd& data);
/// BIC = −2 L + P ln n of a model on `data`.
double Bic(const Gmm& gmm, const Eigen::MatrixXd& data);
/// Number of free parameters P of a K-component, D-dimensional full-covariance mixture.
int ParameterCount(int components, int dim);

/// n samples of the mixture (rows), drawn with `rng`.
Eigen::MatrixXd SampleGmm(const Gmm& gmm, int n, std::mt19937& rng);

}  // namespace motif::learning
