// Gaussian mixture regression against closed forms.
#include "solver/learning/gmr.h"

#include <gtest/gtest.h>

namespace motif::learning {
namespace {

TEST(Gmr, SingleGaussianGivesTheConditionalGaussian) {
  Gmm g;
  g.weights = Eigen::VectorXd::Ones(1);
  g.means = {Eigen::Vector3d(0.5, 1.0, -2.0)};
  Eigen::Matrix3d S;
  S << 0.04, 0.02, -0.01, 0.02, 0.5, 0.1, -0.01, 0.1, 0.3;
  g.covariances = {S};
  Eigen::VectorXd mu;
  Eigen::MatrixXd cov;
  Regress(g, 0.8, mu, cov);
  const Eigen::Vector2d sx = S.block<2, 1>(1, 0);
  const Eigen::Vector2d expected = Eigen::Vector2d(1.0, -2.0) + sx * (0.8 - 0.5) / 0.04;
  const Eigen::Matrix2d expected_cov = S.block<2, 2>(1, 1) - sx * sx.transpose() / 0.04;
  EXPECT_LT((mu - expected).norm(), 1e-12);
  EXPECT_LT((cov - expected_cov).norm(), 1e-12);
}

TEST(Gmr, TwoComponentsBlendAndAddTheirSpread) {
  // Equal components at s = 0 and s = 1 with means 0 and 2 and no correlation with s: halfway,
  // h = ½ each, μ = 1 and Σ = C + ¼ (2 − 0)² = C + 1.
  Gmm g;
  g.weights = Eigen::Vector2d(0.5, 0.5);
  g.means = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(1.0, 2.0)};
  g.covariances = {Eigen::Vector2d(0.1, 0.2).asDiagonal(), Eigen::Vector2d(0.1, 0.2).asDiagonal()};
  const GmrTrajectory r = Regress(g, std::vector<double>{0.0, 0.5, 1.0, 5.0});
  EXPECT_NEAR(r.mean(1, 0), 1.0, 1e-12);
  EXPECT_NEAR(r.covariance[1](0, 0), 0.2 + 1.0, 1e-12);
  // Near each centre the nearer component dominates: h ∝ exp(∓(s−½)/σ²) with σ² = 0.1.
  const double h = 1.0 / (1.0 + std::exp(-5.0));
  EXPECT_NEAR(r.mean(0, 0), 2.0 * (1.0 - h), 1e-9);
  EXPECT_NEAR(r.covariance[0](0, 0), 0.2 + 4.0 * h * (1.0 - h), 1e-9);
  // Far outside the data the responsibilities stay finite.
  EXPECT_NEAR(r.mean(3, 0), 2.0, 1e-9);
  EXPECT_TRUE(r.covariance[3].allFinite());
}

}  // namespace
}  // namespace motif::learning
