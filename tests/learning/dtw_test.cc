// Dynamic time warping: recovery of known warps, band, alignment and time normalisation.
#include "solver/learning/dtw.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

namespace motif::learning {
namespace {

// A 2-D signal with distinct features along its course.
Eigen::Vector2d Signal(double u) {
  return Eigen::Vector2d(std::sin(2 * M_PI * u) + 0.5 * std::sin(5 * M_PI * u), std::cos(3 * M_PI * u) * u);
}

Eigen::MatrixXd Sample(int n, const std::function<double(double)>& warp) {
  Eigen::MatrixXd x(n, 2);
  for (int i = 0; i < n; ++i) x.row(i) = Signal(warp(static_cast<double>(i) / (n - 1))).transpose();
  return x;
}

TEST(Dtw, IdenticalSeriesGiveTheDiagonalAtZeroCost) {
  const Eigen::MatrixXd a = Sample(50, [](double u) { return u; });
  const DtwResult r = Dtw(a, a, 0.1);
  EXPECT_DOUBLE_EQ(r.cost, 0.0);
  ASSERT_EQ(r.path.size(), 50u);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(r.path[i], std::make_pair(i, i));
}

TEST(Dtw, RecoversKnownTimeWarps) {
  // b(j) = f(j/(Tb−1)) is the reference; a(i) = f(w(i/(Ta−1))) for monotone warps w. The
  // path must match sample i of a with the sample of b nearest to w(u_i).
  const int tb = 300;
  const Eigen::MatrixXd b = Sample(tb, [](double u) { return u; });
  const std::vector<std::pair<int, std::function<double(double)>>> warps = {
      {300, [](double u) { return u + 0.25 * std::sin(M_PI * u) / M_PI; }},
      {240, [](double u) { return u * u * (3 - 2 * u) * 0.3 + 0.7 * u; }},
      {360, [](double u) { return std::pow(u, 1.3); }},
      {200, [](double u) { return u - 0.2 * std::sin(2 * M_PI * u) / (2 * M_PI); }},
  };
  for (const auto& [ta, w] : warps) {
    const Eigen::MatrixXd a = Sample(ta, w);
    const DtwResult r = Dtw(a, b, 0.2);
    // Path validity: starts and ends at the corners, unit steps, monotone.
    ASSERT_EQ(r.path.front(), std::make_pair(0, 0));
    ASSERT_EQ(r.path.back(), std::make_pair(ta - 1, tb - 1));
    for (std::size_t k = 1; k < r.path.size(); ++k) {
      const int di = r.path[k].first - r.path[k - 1].first, dj = r.path[k].second - r.path[k - 1].second;
      ASSERT_TRUE((di == 1 && dj == 0) || (di == 0 && dj == 1) || (di == 1 && dj == 1));
    }
    // For each i, the mean matched j against the true warp.
    std::vector<double> sum(ta, 0.0), count(ta, 0.0);
    for (const auto& [i, j] : r.path) {
      sum[i] += j;
      count[i] += 1.0;
    }
    double worst = 0.0, mean = 0.0;
    for (int i = 0; i < ta; ++i) {
      const double truth = w(static_cast<double>(i) / (ta - 1)) * (tb - 1);
      const double e = std::abs(sum[i] / count[i] - truth);
      worst = std::max(worst, e);
      mean += e / ta;
    }
    EXPECT_LT(worst, 3.0) << "Ta = " << ta;  // samples of b (1% of its length)
    EXPECT_LT(mean, 1.0) << "Ta = " << ta;
    // Classic DTW beats the unwarped (linear) matching by far.
    double linear = 0.0;
    for (int i = 0; i < ta; ++i) {
      const int j = static_cast<int>(std::lround(static_cast<double>(i) * (tb - 1) / (ta - 1)));
      linear += (a.row(i) - b.row(j)).squaredNorm();
    }
    EXPECT_LT(r.cost, 0.05 * linear) << "Ta = " << ta;
  }
}

TEST(Dtw, TheBandLimitsThePath) {
  const Eigen::MatrixXd b = Sample(200, [](double u) { return u; });
  const Eigen::MatrixXd a = Sample(200, [](double u) { return u + 0.3 * std::sin(M_PI * u) / M_PI; });
  const DtwResult narrow = Dtw(a, b, 0.02), wide = Dtw(a, b, 0.3);
  for (const auto& [i, j] : narrow.path) EXPECT_LE(std::abs(i - j), 5);
  EXPECT_GT(narrow.cost, 10.0 * wide.cost);  // the true warp (up to 19 samples off) is outside the narrow band
}

TEST(Dtw, StepPenaltyStraightensThePath) {
  const Eigen::MatrixXd b = Sample(100, [](double u) { return u; });
  Eigen::MatrixXd a = b;
  a.col(0).array() *= 1.1;  // a difference of amplitude, not of timing
  const DtwResult free = Dtw(a, b, 0.2), penalised = Dtw(a, b, 0.2, Eigen::VectorXd(), 0.05);
  auto off_diagonal = [](const DtwResult& r) {
    int n = 0;
    for (std::size_t k = 1; k < r.path.size(); ++k)
      n += (r.path[k].first - r.path[k - 1].first) != (r.path[k].second - r.path[k - 1].second);
    return n;
  };
  EXPECT_GT(off_diagonal(free), 0);
  EXPECT_LT(off_diagonal(penalised), off_diagonal(free));
}

TEST(Dtw, AlignSeriesNormalisesTimeToTheAverageTiming) {
  // Copies of the signal with warps u + a sin(πu)/π, a symmetric around 0 and unequal lengths:
  // the aligned series, resampled at the phases, must follow the unwarped signal.
  std::vector<Eigen::MatrixXd> series;
  const std::vector<double> as = {-0.3, -0.15, 0.0, 0.15, 0.3};
  const std::vector<int> lengths = {180, 220, 200, 260, 150};
  for (std::size_t k = 0; k < as.size(); ++k) {
    const double a = as[k];
    series.push_back(Sample(lengths[k], [a](double u) { return u + a * std::sin(M_PI * u) / M_PI; }));
  }
  AlignOptions o;
  o.band = 0.2;
  const Alignment al = AlignSeries(series, o);
  EXPECT_EQ(al.medoid, 2);  // the unwarped middle one
  ASSERT_EQ(al.aligned.size(), series.size());
  EXPECT_DOUBLE_EQ(al.phase[0], 0.0);
  EXPECT_DOUBLE_EQ(al.phase[al.phase.size() - 1], 1.0);
  for (Eigen::Index j = 1; j < al.phase.size(); ++j) EXPECT_GE(al.phase[j], al.phase[j - 1]);
  const std::vector<Eigen::MatrixXd> r = Resample(al, 101);
  double worst = 0.0, mean = 0.0;
  for (const Eigen::MatrixXd& x : r) {
    ASSERT_EQ(x.rows(), 101);
    for (int k = 0; k < 101; ++k) {
      const double e = (x.row(k).transpose() - Signal(k / 100.0)).norm();
      worst = std::max(worst, e);
      mean += e / (101.0 * r.size());
    }
  }
  // The signal spans about ±1.5 and moves up to 14 per unit time; the average of the inverse
  // warps is the identity only to first order in a (second order: ≤ 0.007 in phase).
  EXPECT_LT(worst, 0.15);
  EXPECT_LT(mean, 0.03);
}

TEST(Dtw, InterpolateIsLinearAndClamped) {
  const std::vector<double> t = {0.0, 1.0, 3.0};
  Eigen::MatrixXd x(3, 1);
  x << 0.0, 2.0, 6.0;
  EXPECT_DOUBLE_EQ(Interpolate(t, x, 2.0)[0], 4.0);
  EXPECT_DOUBLE_EQ(Interpolate(t, x, -1.0)[0], 0.0);
  EXPECT_DOUBLE_EQ(Interpolate(t, x, 9.0)[0], 6.0);
}

}  // namespace
}  // namespace motif::learning
