// EM for Gaussian mixtures: recovery of a known mixture, monotone objective, BIC, regularisation.
#include "solver/learning/gmm.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <random>

namespace motif::learning {
namespace {

Gmm KnownMixture() {
  Gmm g;
  g.weights = Eigen::Vector3d(0.5, 0.3, 0.2);
  g.means = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(4.0, 1.0), Eigen::Vector2d(-2.0, 5.0)};
  Eigen::Matrix2d a, b, c;
  a << 1.0, 0.3, 0.3, 0.5;
  b << 0.4, -0.2, -0.2, 0.8;
  c << 0.6, 0.0, 0.0, 0.2;
  g.covariances = {a, b, c};
  return g;
}

// Index of the fitted component nearest to each true one.
std::vector<int> Match(const Gmm& truth, const Gmm& fit) {
  std::vector<int> m;
  for (int k = 0; k < truth.components(); ++k) {
    int best = 0;
    double d = 1e300;
    for (int j = 0; j < fit.components(); ++j)
      if ((fit.means[j] - truth.means[k]).norm() < d) {
        d = (fit.means[j] - truth.means[k]).norm();
        best = j;
      }
    m.push_back(best);
  }
  return m;
}

void ExpectMonotone(const GmmFit& fit) {
  ASSERT_GE(fit.objective.size(), 2u);
  for (std::size_t i = 1; i < fit.objective.size(); ++i)
    EXPECT_GE(fit.objective[i], fit.objective[i - 1] - 1e-9 * std::abs(fit.objective[i - 1])) << "iteration " << i;
  EXPECT_GE(fit.log_likelihood.back(), fit.log_likelihood.front() - 1e-9 * std::abs(fit.log_likelihood.front()));
}

TEST(Gmm, RecoversAKnownMixtureFromItsSamples) {
  const Gmm truth = KnownMixture();
  std::mt19937 rng(42);
  const Eigen::MatrixXd x = SampleGmm(truth, 6000, rng);
  const GmmFit fit = FitGmm(x, 3);
  EXPECT_TRUE(fit.converged);
  ExpectMonotone(fit);
  EXPECT_GT(fit.log_likelihood.back(), fit.log_likelihood.front());
  const std::vector<int> m = Match(truth, fit.gmm);
  EXPECT_NE(m[0], m[1]);
  EXPECT_NE(m[1], m[2]);
  EXPECT_NE(m[0], m[2]);
  for (int k = 0; k < 3; ++k) {
    const int j = m[k];
    EXPECT_NEAR(fit.gmm.weights[j], truth.weights[k], 0.02) << k;
    EXPECT_LT((fit.gmm.means[j] - truth.means[k]).norm(), 0.06) << k;
    EXPECT_LT((fit.gmm.covariances[j] - truth.covariances[k]).norm(), 0.12 * truth.covariances[k].norm()) << k;
  }
  // The fit explains the data at least as well as the truth does (it is the maximum).
  EXPECT_GE(LogLikelihood(fit.gmm, x), LogLikelihood(truth, x) - 1e-6 * std::abs(LogLikelihood(truth, x)));
  EXPECT_NEAR(fit.log_likelihood.back(), LogLikelihood(fit.gmm, x), 1e-6 * std::abs(fit.log_likelihood.back()));
}

TEST(Gmm, ObjectiveNeverDecreasesEvenWithTooManyComponents) {
  // Overlapping data and more components than structure: EM wanders a long way, monotonically.
  std::mt19937 rng(7);
  std::normal_distribution<double> n;
  Eigen::MatrixXd x(800, 3);
  for (int i = 0; i < 800; ++i) {
    const double s = i / 799.0;
    x.row(i) << s, std::sin(4 * s) + 0.1 * n(rng), 0.3 * s * s + 0.05 * n(rng);
  }
  for (int K : {2, 5, 12}) {
    GmmOptions o;
    o.seed = 3;
    o.tolerance = 1e-10;
    o.max_iterations = 400;
    const GmmFit fit = FitGmm(x, K, o);
    ExpectMonotone(fit);
    EXPECT_GT(fit.iterations, 5) << K;
  }
}

TEST(Gmm, BicPicksTheTrueNumberOfComponents) {
  std::mt19937 rng(5);
  const Eigen::MatrixXd x = SampleGmm(KnownMixture(), 3000, rng);
  const GmmSelection sel = SelectGmm(x, 1, 8);
  EXPECT_EQ(sel.best.gmm.components(), 3);
  ASSERT_EQ(sel.tried.size(), sel.bic.size());
  // The ladder plus bisection tries the neighbours of the winner, not every K.
  EXPECT_NE(std::find(sel.tried.begin(), sel.tried.end(), 2), sel.tried.end());
  EXPECT_NE(std::find(sel.tried.begin(), sel.tried.end(), 4), sel.tried.end());
  EXPECT_LT(sel.tried.size(), 8u);
  EXPECT_NEAR(sel.best.bic, Bic(sel.best.gmm, x), 1e-6 * std::abs(sel.best.bic));
  EXPECT_EQ(ParameterCount(3, 2), 2 + 6 + 9);
}

TEST(Gmm, DeterministicForASeed) {
  std::mt19937 rng(9);
  const Eigen::MatrixXd x = SampleGmm(KnownMixture(), 500, rng);
  GmmOptions o;
  o.seed = 11;
  const GmmFit a = FitGmm(x, 4, o), b = FitGmm(x, 4, o);
  ASSERT_EQ(a.objective.size(), b.objective.size());
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(a.gmm.means[k], b.gmm.means[k]);
    EXPECT_EQ(a.gmm.covariances[k], b.gmm.covariances[k]);
  }
}

TEST(Gmm, RegularisationKeepsDegenerateDataPositiveDefinite) {
  // A constant dimension and duplicated points: the prior keeps every Σ_k invertible.
  Eigen::MatrixXd x(200, 3);
  for (int i = 0; i < 200; ++i) x.row(i) << (i % 4), 0.5 * (i % 4), 7.0;
  const GmmFit fit = FitGmm(x, 4);
  ExpectMonotone(fit);
  for (const Eigen::MatrixXd& S : fit.gmm.covariances) {
    ASSERT_TRUE(S.allFinite());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S).eigenvalues().minCoeff(), 0.0);
  }
  EXPECT_TRUE(std::isfinite(fit.log_likelihood.back()));
}

TEST(Gmm, RejectsImpossibleComponentCounts) {
  const Eigen::MatrixXd x = Eigen::MatrixXd::Random(5, 2);
  EXPECT_THROW(FitGmm(x, 0), std::invalid_argument);
  EXPECT_THROW(FitGmm(x, 6), std::invalid_argument);
}

}  // namespace
}  // namespace motif::learning
