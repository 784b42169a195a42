#include "solver/learning/gmm.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace motif::learning {
namespace {

constexpr double kLog2Pi = 1.8378770664093453;  // ln(2π)

// Cholesky factor of a covariance; a matrix that is not numerically positive definite gets a
// small multiple of its trace added until it is.
Eigen::LLT<Eigen::MatrixXd> Factor(const Eigen::MatrixXd& S) {
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  double jitter = 1e-12 * std::max(S.trace(), 1e-300);
  while (llt.info() != Eigen::Success) {
    llt.compute(S + jitter * Eigen::MatrixXd::Identity(S.rows(), S.cols()));
    jitter *= 10.0;
  }
  return llt;
}

// log π_k + log N(x_i | μ_k, Σ_k) for every point (columns of xt, D×n) and component → n×K.
Eigen::MatrixXd LogJoint(const Gmm& gmm, const Eigen::MatrixXd& xt) {
  const int n = static_cast<int>(xt.cols()), d = static_cast<int>(xt.rows()), K = gmm.components();
  Eigen::MatrixXd lj(n, K);
  for (int k = 0; k < K; ++k) {
    const Eigen::LLT<Eigen::MatrixXd> llt = Factor(gmm.covariances[k]);
    const Eigen::MatrixXd L = llt.matrixL();
    const double log_det = 2.0 * L.diagonal().array().log().sum();
    Eigen::MatrixXd y = xt.colwise() - gmm.means[k];
    L.triangularView<Eigen::Lower>().solveInPlace(y);
    const double c = std::log(std::max(gmm.weights[k], 1e-300)) - 0.5 * (d * kLog2Pi + log_det);
    lj.col(k) = (c - 0.5 * y.colwise().squaredNorm().array()).matrix().transpose();
  }
  return lj;
}

// Row-wise log-sum-exp of lj (n×K) → n; lj becomes the responsibilities.
Eigen::VectorXd Normalise(Eigen::MatrixXd& lj) {
  Eigen::VectorXd lse(lj.rows());
  for (Eigen::Index i = 0; i < lj.rows(); ++i) {
    const double m = lj.row(i).maxCoeff();
    const double s = (lj.row(i).array() - m).exp().sum();
    lse[i] = m + std::log(s);
    lj.row(i) = (lj.row(i).array() - lse[i]).exp();
  }
  return lse;
}

double Penalty(const Gmm& gmm, const Eigen::VectorXd& psi) {
  double p = 0.0;
  for (int k = 0; k < gmm.components(); ++k) {
    const Eigen::LLT<Eigen::MatrixXd> llt = Factor(gmm.covariances[k]);
    // tr(Ψ Σ⁻¹) with diagonal Ψ = Σ_j ψ_j (Σ⁻¹)_jj
    const Eigen::MatrixXd inv = llt.solve(Eigen::MatrixXd::Identity(psi.size(), psi.size()));
    p += (psi.array() * inv.diagonal().array()).sum();
  }
  return 0.5 * p;
}

// MAP M-step from responsibilities r (n×K). Components with (numerically) no points keep
// their previous mean and covariance.
void MStep(const Eigen::MatrixXd& xt, const Eigen::MatrixXd& r, const Eigen::VectorXd& psi, Gmm& gmm) {
  const int n = static_cast<int>(xt.cols()), d = static_cast<int>(xt.rows()), K = static_cast<int>(r.cols());
  gmm.weights.resize(K);
  gmm.means.resize(K, Eigen::VectorXd::Zero(d));
  gmm.covariances.resize(K, Eigen::MatrixXd::Identity(d, d));
  for (int k = 0; k < K; ++k) {
    const double nk = r.col(k).sum();
    gmm.weights[k] = nk / n;
    if (nk < 1e-200) continue;
    gmm.means[k] = xt * r.col(k) / nk;
    const Eigen::MatrixXd diff = xt.colwise() - gmm.means[k];
    const Eigen::MatrixXd weighted = diff * r.col(k).asDiagonal();
    Eigen::MatrixXd S = weighted * diff.transpose() / nk;
    S.diagonal() += psi / nk;
    gmm.covariances[k] = 0.5 * (S + S.transpose());
  }
  gmm.weights /= gmm.weights.sum();
}

// k-means++ seeding and Lloyd iterations on standardised data; returns hard labels.
std::vector<int> KMeans(const Eigen::MatrixXd& zt, int K, int iterations, std::mt19937& rng) {
  const int n = static_cast<int>(zt.cols());
  Eigen::MatrixXd centres(zt.rows(), K);
  std::uniform_int_distribution<int> first(0, n - 1);
  centres.col(0) = zt.col(first(rng));
  Eigen::VectorXd d2 = (zt.colwise() - centres.col(0)).colwise().squaredNorm().transpose();
  for (int k = 1; k < K; ++k) {
    const double total = d2.sum();
    int pick = 0;
    if (total > 0.0) {
      std::uniform_real_distribution<double> u(0.0, total);
      double target = u(rng), acc = 0.0;
      pick = n - 1;
      for (int i = 0; i < n; ++i) {
        acc += d2[i];
        if (acc >= target) {
          pick = i;
          break;
        }
      }
    } else {
      pick = first(rng);
    }
    centres.col(k) = zt.col(pick);
    d2 = d2.cwiseMin((zt.colwise() - centres.col(k)).colwise().squaredNorm().transpose());
  }
  std::vector<int> label(n, 0);
  for (int it = 0; it <= iterations; ++it) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      int best = 0;
      (centres.colwise() - zt.col(i)).colwise().squaredNorm().minCoeff(&best);
      changed |= best != label[i];
      label[i] = best;
    }
    if (it > 0 && !changed) break;
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(zt.rows(), K);
    Eigen::VectorXd count = Eigen::VectorXd::Zero(K);
    for (int i = 0; i < n; ++i) {
      sum.col(label[i]) += zt.col(i);
      count[label[i]] += 1.0;
    }
    for (int k = 0; k < K; ++k) {
      if (count[k] > 0.0) {
        centres.col(k) = sum.col(k) / count[k];
      } else {
        // Empty cluster: restart it at the point farthest from its centre.
        int far = 0;
        Eigen::VectorXd dist(n);
        for (int i = 0; i < n; ++i) dist[i] = (zt.col(i) - centres.col(label[i])).squaredNorm();
        dist.maxCoeff(&far);
        centres.col(k) = zt.col(far);
        label[far] = k;
      }
    }
  }
  return label;
}

}  // namespace

int ParameterCount(int components, int dim) {
  return (components - 1) + components * dim + components * dim * (dim + 1) / 2;
}

Eigen::VectorXd LogDensity(const Gmm& gmm, const Eigen::MatrixXd& data) {
  Eigen::MatrixXd lj = LogJoint(gmm, data.transpose());
  return Normalise(lj);
}

double LogLikelihood(const Gmm& gmm, const Eigen::MatrixXd& data) { return LogDensity(gmm, data).sum(); }

double Bic(const Gmm& gmm, const Eigen::MatrixXd& data) {
  return -2.0 * LogLikelihood(gmm, data) + ParameterCount(gmm.components(), gmm.dim()) * std::log(double(data.rows()));
}

GmmFit FitGmm(const Eigen::MatrixXd& data, int components, const GmmOptions& options) {
  const int n = static_cast<int>(data.rows()), d = static_cast<int>(data.cols());
  if (components < 1 || n < components) throw std::invalid_argument("FitGmm: need 1 ≤ K ≤ number of points");
  const Eigen::MatrixXd xt = data.transpose();
  const Eigen::VectorXd mean = xt.rowwise().mean();
  const Eigen::VectorXd var = (xt.colwise() - mean).array().square().rowwise().mean();
  const Eigen::VectorXd psi = (options.regularization * var.array() + 1e-12).matrix();
  Eigen::VectorXd inv_std(d);
  for (int j = 0; j < d; ++j) inv_std[j] = var[j] > 0.0 ? 1.0 / std::sqrt(var[j]) : 1.0;
  const Eigen::MatrixXd zt = inv_std.asDiagonal() * (xt.colwise() - mean);

  std::mt19937 rng(options.seed);
  const std::vector<int> label = KMeans(zt, components, options.kmeans_iterations, rng);
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(n, components);
  for (int i = 0; i < n; ++i) r(i, label[i]) = 1.0;

  GmmFit fit;
  Gmm& gmm = fit.gmm;
  MStep(xt, r, psi, gmm);
  for (int it = 0;; ++it) {
    r = LogJoint(gmm, xt);
    const double L = Normalise(r).sum();
    const double F = L - Penalty(gmm, psi);
    fit.log_likelihood.push_back(L);
    fit.objective.push_back(F);
    if (it > 0 && F - fit.objective[it - 1] < options.tolerance * n) {
      fit.converged = true;
      break;
    }
    if (it >= options.max_iterations) break;
    MStep(xt, r, psi, gmm);
    fit.iterations = it + 1;
  }
  fit.bic = -2.0 * fit.log_likelihood.back() + ParameterCount(components, d) * std::log(static_cast<double>(n));
  return fit;
}

GmmSelection SelectGmm(const Eigen::MatrixXd& data, int min_components, int max_components,
                       const GmmOptions& options, int patience) {
  const int n = static_cast<int>(data.rows());
  min_components = std::max(1, min_components);
  max_components = std::min(std::max(min_components, max_components), n);
  GmmSelection sel;
  int since_best = 0;
  for (int k = min_components; k <= max_components; ++k) {
    GmmFit fit = FitGmm(data, k, options);
    sel.tried.push_back(k);
    sel.bic.push_back(fit.bic);
    if (sel.tried.size() == 1 || fit.bic < sel.best.bic) {
      sel.best = std::move(fit);
      since_best = 0;
    } else if (++since_best >= patience) {
      break;
    }
  }
  return sel;
}

Eigen::MatrixXd SampleGmm(const Gmm& gmm, int n, std::mt19937& rng) {
  const int d = gmm.dim();
  std::discrete_distribution<int> pick(gmm.weights.data(), gmm.weights.data() + gmm.weights.size());
  std::normal_distribution<double> normal;
  std::vector<Eigen::MatrixXd> L;
  for (const Eigen::MatrixXd& S : gmm.covariances) L.push_back(Factor(S).matrixL());
  Eigen::MatrixXd out(n, d);
  for (int i = 0; i < n; ++i) {
    const int k = pick(rng);
    Eigen::VectorXd z(d);
    for (int j = 0; j < d; ++j) z[j] = normal(rng);
    out.row(i) = (gmm.means[k] + L[k] * z).transpose();
  }
  return out;
}

}  // namespace motif::learning
