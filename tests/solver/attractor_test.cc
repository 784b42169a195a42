// Sequential linear attractor: convergence, via-points, unspecified targets, adjoint.
#include "solver/attractor.h"

#include "model/error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace motif {
namespace {

TEST(Attractor, CriticallyDampedReachesTheTargetWithoutOvershoot) {
  Attractor a;
  a.Resize(2, {AttractorGains{6.0, 1.0}});
  a.Reset(Eigen::Vector2d(0.0, 1.0), Eigen::VectorXd());
  ViaPoint p;
  p.time = 10.0;
  p.target = Eigen::Vector2d(1.0, -2.0);
  a.SetViaPoints({p}, a.reference());
  const double dt = 0.001;
  double max0 = -1e9, min1 = 1e9;
  for (int k = 0; k < 2000; ++k) {
    a.Step(dt);
    max0 = std::max(max0, a.reference()[0]);
    min1 = std::min(min1, a.reference()[1]);
  }
  EXPECT_LE(max0, 1.0);   // monotone approach, no overshoot
  EXPECT_GE(min1, -2.0);
  // ω t = 12: the continuous-time residual (1 + ωt) e^{−ωt} is 8e-5 of the distance.
  EXPECT_NEAR(a.reference()[0], 1.0, 1e-4);
  EXPECT_NEAR(a.reference()[1], -2.0, 3e-4);
  EXPECT_NEAR(a.time(), 2.0, 1e-12);
}

TEST(Attractor, ViaPointsSwitchAtTheirTimesAndUnspecifiedComponentsHold) {
  Attractor a;
  a.Resize(3, {AttractorGains{5.0, 1.0}});
  a.Reset(Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::VectorXd());
  ViaPoint p1, p2, p3;
  p1.time = 0.5;
  p1.target = Eigen::Vector3d(1.0, 0.0, 0.0);
  p1.specified = {true, false, false};
  p2.time = 1.0;
  p2.target = Eigen::Vector3d(0.0, 2.0, 0.0);
  p2.specified = {false, true, false};
  p3.time = 1.5;
  p3.target = Eigen::Vector3d(-1.0, -1.0, -1.0);
  const Eigen::Vector3d hold(0.1, 0.25, 0.35);  // "current descriptor values"
  a.SetViaPoints({p1, p2, p3}, hold);
  const Eigen::MatrixXd& T = a.resolved_targets();
  // Unspecified: the previous via-point's value, and for the first the hold value.
  EXPECT_EQ(T.col(0), Eigen::Vector3d(1.0, 0.25, 0.35));
  EXPECT_EQ(T.col(1), Eigen::Vector3d(1.0, 2.0, 0.35));
  EXPECT_EQ(T.col(2), Eigen::Vector3d(-1.0, -1.0, -1.0));
  EXPECT_EQ(a.sources()(1, 0), -1);
  EXPECT_EQ(a.sources()(0, 1), 0);
  EXPECT_EQ(a.sources()(2, 1), -1);
  const double dt = 0.01;
  for (int k = 0; k < 200; ++k) {
    const double t = k * dt;
    a.Step(dt);
    const int expected = t < 0.5 - 1e-9 ? 0 : t < 1.0 - 1e-9 ? 1 : 2;
    EXPECT_EQ(a.last_active(), expected) << "t = " << t;
    EXPECT_EQ(a.target(), T.col(expected));
  }
  // The reference did not jump at the start: first step moves by O(dt²).
  Attractor b;
  b.Resize(3, {AttractorGains{5.0, 1.0}});
  b.Reset(hold, Eigen::VectorXd());
  b.SetViaPoints({p1, p2, p3}, hold);
  b.Step(dt);
  EXPECT_LT((b.reference() - hold).norm(), dt * dt * 25.0 * 1.0 + 1e-15);
}

TEST(Attractor, AdjointMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0.0, 1.0);
  const int m = 3, T = 150;
  const double dt = 0.01;
  std::vector<AttractorGains> gains = {{4.0, 1.0}, {7.0, 0.7}, {10.0, 1.3}};
  std::vector<ViaPoint> vps(3);
  for (int k = 0; k < 3; ++k) {
    vps[k].time = 0.4 * (k + 1);
    vps[k].target = Eigen::Vector3d(N(rng), N(rng), N(rng));
  }
  vps[1].specified = {true, false, true};
  const Eigen::Vector3d r0(0.3, -0.2, 0.5), v0(0.1, 0.0, -0.3);
  Eigen::MatrixXd mu(m, T + 1), w(m, T + 1);
  for (int t = 0; t <= T; ++t)
    for (int d = 0; d < m; ++d) {
      mu(d, t) = std::sin(0.05 * t + d);
      w(d, t) = 1.0 + 0.5 * std::cos(0.03 * t * (d + 1));
    }
  auto cost = [&](const Eigen::MatrixXd& targets, Eigen::MatrixXd* dC_dr, std::vector<int>* active,
                  Eigen::MatrixXi* sources) {
    Attractor a;
    a.Resize(m, gains);
    a.Reset(r0, v0);
    a.SetViaPoints(vps, r0);
    a.SetTargets(targets);
    double C = 0.0;
    if (dC_dr) dC_dr->setZero(m, T + 1);
    if (active) active->clear();
    for (int t = 0; t < T; ++t) {
      a.Step(dt);
      if (active) active->push_back(a.last_active());
      const Eigen::VectorXd d = a.reference() - mu.col(t + 1);
      C += 0.5 * (w.col(t + 1).array() * d.array().square()).sum();
      if (dC_dr) dC_dr->col(t + 1) = w.col(t + 1).cwiseProduct(d);
    }
    if (sources) *sources = a.sources();
    return C;
  };
  Eigen::MatrixXd theta(m, 3);
  for (int k = 0; k < 3; ++k) theta.col(k) = vps[k].target;
  Eigen::MatrixXd dC_dr;
  std::vector<int> active;
  Eigen::MatrixXi sources;
  cost(theta, &dC_dr, &active, &sources);
  Attractor probe;
  probe.Resize(m, gains);
  Eigen::MatrixXd grad(m, 3);
  Eigen::VectorXd omega(m), zeta(m);
  for (int d = 0; d < m; ++d) omega[d] = gains[d].omega, zeta[d] = gains[d].zeta;
  AttractorAdjoint(omega, zeta, dt, active, sources, dC_dr, grad);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k)
    for (int d = 0; d < m; ++d) {
      Eigen::MatrixXd tp = theta, tm = theta;
      tp(d, k) += h;
      tm(d, k) -= h;
      const double fd = (cost(tp, nullptr, nullptr, nullptr) - cost(tm, nullptr, nullptr, nullptr)) / (2 * h);
      if (sources(d, k) != k) {
        EXPECT_EQ(grad(d, k), 0.0);  // unspecified: no own gradient
        EXPECT_NEAR(fd, 0.0, 1e-9);
      } else {
        EXPECT_NEAR(grad(d, k), fd, 1e-7 * (1.0 + std::abs(fd))) << "via-point " << k << " dim " << d;
      }
    }
}

TEST(Attractor, BadInputThrows) {
  Attractor a;
  EXPECT_THROW(a.Resize(2, {AttractorGains{-1.0, 1.0}}), InputError);
  EXPECT_THROW(a.Resize(2, {AttractorGains{}, AttractorGains{}, AttractorGains{}}), InputError);
  a.Resize(2, {AttractorGains{}});
  ViaPoint p;
  p.time = 1.0;
  p.target = Eigen::Vector3d::Zero();
  EXPECT_THROW(a.SetViaPoints({p}, Eigen::Vector2d::Zero()), InputError);  // wrong size
  p.target = Eigen::Vector2d(0.0, NAN);
  EXPECT_THROW(a.SetViaPoints({p}, Eigen::Vector2d::Zero()), InputError);  // NaN
  p.target = Eigen::Vector2d::Zero();
  ViaPoint q = p;
  q.time = 0.5;
  EXPECT_THROW(a.SetViaPoints({p, q}, Eigen::Vector2d::Zero()), InputError);  // not increasing
  EXPECT_THROW(a.Step(0.2), InputError);  // ω dt = 1.2
  EXPECT_THROW(a.Step(-0.01), InputError);
}

}  // namespace
}  // namespace motif
