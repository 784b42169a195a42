#include "solver/learning/gmm.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>
#include <stdexcept>

namespace motif::learning {
namespace {

constexpr double kLog2Pi = 1.8378770664093453;  // ln(2π)

// Cholesky factor of a covariance; a matrix that is not numerically positive definite gets a
// small multiple of its trace added until it is. Non-finite entries are a broken invariant.
Eigen::LLT<Eigen::MatrixXd> Factor(const Eigen::MatrixXd& S) {
  if (!S.allFinite()) throw std::logic_error("gmm: covariance with non-finite entries");
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  double jitter = 1e-12 * std::max(std::abs(S.trace()), 1e-300);
  for (int tries = 0; llt.info() != Eigen::Success; ++tries) {
    if (tries > 40) throw std::logic_error("gmm: covariance is not positive semi-definite");
    llt.compute(S + jitter * Eigen::MatrixXd::Identity(S.rows(), S.cols()));
    jitter *= 10.0;
  }
  return llt;
}

// Precomputed factor of one component: Cholesky factor L of Σ_k and
// c_k = log π_k − ½ (D ln 2π + ln |Σ_k|).
struct Factored {
  Eigen::MatrixXd L;
  double c = 0.0;
};

std::vector<Factored> FactorAll(const Gmm& gmm) {
  std::vector<Factored> f(gmm.components());
  const int d = gmm.dim();
  for (int k = 0; k < gmm.components(); ++k) {
    f[k].L = Factor(gmm.covariances[k]).matrixL();
    const double log_det = 2.0 * f[k].L.diagonal().array().log().sum();
    f[k].c = std::log(std::max(gmm.weights[k], 1e-300)) - 0.5 * (d * kLog2Pi + log_det);
  }
  return f;
}

// lj(k, i) = log π_k + log N(x_i | μ_k, Σ_k) for the columns x_i of xt (D×n); lj is K×n.
// D is a compile-time constant for the common small dimensions (unrolled loops), else -1.
template <int D>
void LogJointKernel(const std::vector<Factored>& f, const Gmm& gmm, const Eigen::MatrixXd& xt, Eigen::MatrixXd& lj) {
  const int n = static_cast<int>(xt.cols());
  const int d = D > 0 ? D : static_cast<int>(xt.rows());
  std::vector<double> y(d);
  for (int k = 0; k < gmm.components(); ++k) {
    const double* L = f[k].L.data();  // column-major d×d
    const double* mu = gmm.means[k].data();
    double inv_diag[16];
    const bool small = d <= 16;
    if (small)
      for (int a = 0; a < d; ++a) inv_diag[a] = 1.0 / L[a + a * d];
    for (int i = 0; i < n; ++i) {
      const double* x = xt.data() + static_cast<std::ptrdiff_t>(i) * d;
      double maha = 0.0;
      // Forward substitution L y = x − μ.
      for (int a = 0; a < d; ++a) {
        double v = x[a] - mu[a];
        for (int b = 0; b < a; ++b) v -= L[a + b * d] * y[b];
        v = small ? v * inv_diag[a] : v / L[a + a * d];
        y[a] = v;
        maha += v * v;
      }
      lj(k, i) = f[k].c - 0.5 * maha;
    }
  }
}

void LogJoint(const Gmm& gmm, const Eigen::MatrixXd& xt, Eigen::MatrixXd& lj) {
  const std::vector<Factored> f = FactorAll(gmm);
  lj.resize(gmm.components(), xt.cols());
  switch (xt.rows()) {
    case 2: return LogJointKernel<2>(f, gmm, xt, lj);
    case 3: return LogJointKernel<3>(f, gmm, xt, lj);
    case 4: return LogJointKernel<4>(f, gmm, xt, lj);
    case 5: return LogJointKernel<5>(f, gmm, xt, lj);
    case 6: return LogJointKernel<6>(f, gmm, xt, lj);
    default: return LogJointKernel<-1>(f, gmm, xt, lj);
  }
}

// Column-wise log-sum-exp of lj (K×n) → total Σ_i log p(x_i); lj becomes the
// responsibilities r(k, i).
double Normalise(Eigen::MatrixXd& lj) {
  const int K = static_cast<int>(lj.rows());
  double total = 0.0;
  for (Eigen::Index i = 0; i < lj.cols(); ++i) {
    double* c = lj.data() + i * K;
    double m = c[0];
    for (int k = 1; k < K; ++k) m = std::max(m, c[k]);
    double sum = 0.0;
    for (int k = 0; k < K; ++k) {
      // exp(−50) ≈ 2e-22 is below the rounding of the sum; skipping it avoids the slow
      // underflow path of exp.
      const double v = c[k] - m;
      c[k] = v < -50.0 ? 0.0 : std::exp(v);
      sum += c[k];
    }
    const double inv = 1.0 / sum;
    for (int k = 0; k < K; ++k) c[k] *= inv;
    total += m + std::log(sum);
  }
  return total;
}

// ½ Σ_k tr(Ψ Σ_k⁻¹) for diagonal Ψ.
double Penalty(const Gmm& gmm, const Eigen::VectorXd& psi) {
  double p = 0.0;
  for (int k = 0; k < gmm.components(); ++k) {
    const Eigen::MatrixXd L = Factor(gmm.covariances[k]).matrixL();
    // Σ⁻¹ = L⁻ᵀ L⁻¹, so tr(Ψ Σ⁻¹) = Σ_j ψ_j ‖L⁻¹ e_j‖².
    Eigen::MatrixXd Linv = Eigen::MatrixXd::Identity(L.rows(), L.cols());
    L.triangularView<Eigen::Lower>().solveInPlace(Linv);
    p += (Linv.colwise().squaredNorm().transpose().array() * psi.array()).sum();
  }
  return 0.5 * p;
}

// MAP M-step from responsibilities r (K×n), two passes (means, then scatter about them).
// Components with (numerically) no points keep their previous mean and covariance.
template <int D>
void ScatterKernel(const Eigen::MatrixXd& xt, const Eigen::MatrixXd& r, int k, const double* mu, double* s) {
  const int n = static_cast<int>(xt.cols());
  const int d = D > 0 ? D : static_cast<int>(xt.rows());
  const int K = static_cast<int>(r.rows());
  double e[16];
  std::vector<double> big(d > 16 ? d : 0);
  double* ev = d > 16 ? big.data() : e;
  for (int i = 0; i < n; ++i) {
    const double w = r.data()[k + static_cast<std::ptrdiff_t>(i) * K];
    if (w == 0.0) continue;
    const double* x = xt.data() + static_cast<std::ptrdiff_t>(i) * d;
    for (int a = 0; a < d; ++a) ev[a] = x[a] - mu[a];
    for (int b = 0; b < d; ++b) {
      const double wb = w * ev[b];
      for (int a = b; a < d; ++a) s[a + b * d] += wb * ev[a];
    }
  }
}

void MStep(const Eigen::MatrixXd& xt, const Eigen::MatrixXd& r, const Eigen::VectorXd& psi, Gmm& gmm) {
  const int n = static_cast<int>(xt.cols()), d = static_cast<int>(xt.rows()), K = static_cast<int>(r.rows());
  gmm.weights.resize(K);
  gmm.means.resize(K, Eigen::VectorXd::Zero(d));
  gmm.covariances.resize(K, Eigen::MatrixXd::Identity(d, d));
  const Eigen::VectorXd nk = r.rowwise().sum();
  const Eigen::MatrixXd sums = xt * r.transpose();  // d×K
  for (int k = 0; k < K; ++k) {
    gmm.weights[k] = nk[k] / n;
    if (nk[k] < 1e-200) continue;
    gmm.means[k] = sums.col(k) / nk[k];
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(d, d);
    switch (d) {
      case 2: ScatterKernel<2>(xt, r, k, gmm.means[k].data(), S.data()); break;
      case 3: ScatterKernel<3>(xt, r, k, gmm.means[k].data(), S.data()); break;
      case 4: ScatterKernel<4>(xt, r, k, gmm.means[k].data(), S.data()); break;
      case 5: ScatterKernel<5>(xt, r, k, gmm.means[k].data(), S.data()); break;
      case 6: ScatterKernel<6>(xt, r, k, gmm.means[k].data(), S.data()); break;
      default: ScatterKernel<-1>(xt, r, k, gmm.means[k].data(), S.data()); break;
    }
    S /= nk[k];
    S.diagonal() += psi / nk[k];
    gmm.covariances[k] = S.selfadjointView<Eigen::Lower>();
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
    const int d = static_cast<int>(zt.rows());
    for (int i = 0; i < n; ++i) {
      const double* x = zt.data() + static_cast<std::ptrdiff_t>(i) * d;
      int best = 0;
      double best_d2 = std::numeric_limits<double>::infinity();
      for (int k = 0; k < K; ++k) {
        const double* c = centres.data() + static_cast<std::ptrdiff_t>(k) * d;
        double dist2 = 0.0;
        for (int a = 0; a < d; ++a) dist2 += (x[a] - c[a]) * (x[a] - c[a]);
        if (dist2 < best_d2) {
          best_d2 = dist2;
          best = k;
        }
      }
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
  Eigen::MatrixXd lj;
  LogJoint(gmm, data.transpose(), lj);
  Eigen::VectorXd out(lj.cols());
  for (Eigen::Index i = 0; i < lj.cols(); ++i) {
    const double m = lj.col(i).maxCoeff();
    out[i] = m + std::log((lj.col(i).array() - m).exp().sum());
  }
  return out;
}

double LogLikelihood(const Gmm& gmm, const Eigen::MatrixXd& data) { return LogDensity(gmm, data).sum(); }

double Bic(const Gmm& gmm, const Eigen::MatrixXd& data) {
  return -2.0 * LogLikelihood(gmm, data) + ParameterCount(gmm.components(), gmm.dim()) * std::log(double(data.rows()));
}

GmmFit FitGmm(const Eigen::MatrixXd& data, int components, const GmmOptions& options) {
  const int n = static_cast<int>(data.rows()), d = static_cast<int>(data.cols());
  if (components < 1 || n < components) throw std::invalid_argument("FitGmm: need 1 ≤ K ≤ number of points");
  // EM runs on the data standardised per dimension, z = (x − m) / σ; the prior Ψ, the
  // objective up to the constant −n Σ_j ln σ_j, and the fitted model map back exactly.
  const Eigen::MatrixXd xt = data.transpose();
  const Eigen::VectorXd mean = xt.rowwise().mean();
  const Eigen::VectorXd var = (xt.colwise() - mean).array().square().rowwise().mean();
  Eigen::VectorXd sd(d), psi(d);
  for (int j = 0; j < d; ++j) {
    sd[j] = var[j] > 1e-24 ? std::sqrt(var[j]) : 1.0;
    psi[j] = (options.regularization * var[j] + 1e-12) / (sd[j] * sd[j]);
  }
  const Eigen::MatrixXd zt = sd.cwiseInverse().asDiagonal() * (xt.colwise() - mean);
  const double log_jacobian = n * sd.array().log().sum();

  std::mt19937 rng(options.seed);
  std::vector<int> label;
  if (options.kmeans_scale.size() == d) {
    label = KMeans(options.kmeans_scale.asDiagonal() * zt, components, options.kmeans_iterations, rng);
  } else {
    label = KMeans(zt, components, options.kmeans_iterations, rng);
  }
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(components, n);
  for (int i = 0; i < n; ++i) r(label[i], i) = 1.0;

  GmmFit fit;
  Gmm z;  // the model in standardised coordinates
  MStep(zt, r, psi, z);
  for (int it = 0;; ++it) {
    LogJoint(z, zt, r);
    const double L = Normalise(r) - log_jacobian;
    const double F = L - Penalty(z, psi);
    fit.log_likelihood.push_back(L);
    fit.objective.push_back(F);
    if (it > 0 && F - fit.objective[it - 1] < options.tolerance * n) {
      fit.converged = true;
      break;
    }
    if (it >= options.max_iterations) break;
    MStep(zt, r, psi, z);
    fit.iterations = it + 1;
  }
  fit.gmm.weights = z.weights;
  for (int k = 0; k < components; ++k) {
    fit.gmm.means.push_back(mean + sd.cwiseProduct(z.means[k]));
    fit.gmm.covariances.push_back(sd.asDiagonal() * z.covariances[k] * sd.asDiagonal());
  }
  fit.bic = -2.0 * fit.log_likelihood.back() + ParameterCount(components, d) * std::log(static_cast<double>(n));
  return fit;
}

GmmSelection SelectGmm(const Eigen::MatrixXd& data, int min_components, int max_components,
                       const GmmOptions& options, int search_iterations) {
  const int n = static_cast<int>(data.rows());
  const int lo = std::max(1, min_components);
  const int hi = std::min(std::max(lo, max_components), n);
  GmmSelection sel;
  GmmOptions quick = options;
  quick.max_iterations = std::min(options.max_iterations, std::max(1, search_iterations));
  std::map<int, double> bic;
  auto evaluate = [&](int k) {
    if (bic.count(k)) return;
    bic[k] = FitGmm(data, k, quick).bic;
    sel.tried.push_back(k);
    sel.bic.push_back(bic[k]);
  };
  // Coarse: a geometric ladder (ratio ≈ 1.5) from lo to hi, both ends included.
  for (double k = lo; static_cast<int>(k) < hi; k = std::max(k + 1.0, std::round(k * 1.5))) evaluate(static_cast<int>(k));
  evaluate(hi);
  // Fine: bisect the gaps on both sides of the best K until they are closed.
  while (true) {
    const auto best = std::min_element(bic.begin(), bic.end(),
                                       [](const auto& a, const auto& b) { return a.second < b.second; });
    const int k = best->first;
    const auto next = std::next(best);
    const int below = best == bic.begin() ? k : std::prev(best)->first;
    const int above = next == bic.end() ? k : next->first;
    if (k - below <= 1 && above - k <= 1) break;
    if (above - k >= k - below) evaluate((k + above) / 2);
    else evaluate((below + k + 1) / 2);
  }
  const int k = std::min_element(bic.begin(), bic.end(), [](const auto& a, const auto& b) {
                  return a.second < b.second;
                })->first;
  sel.best = FitGmm(data, k, options);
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
