#pragma once
// Finite-difference checks of the kinematic Jacobians of model/kinematics.h, shared by
// tests/model/jacobian_test.cc (robots built in code, the bundled humanoid) and
// tests/robots/baxter_jacobian_test.cc (Baxter from ../shared).
//
// For every coordinate i, forward kinematics is evaluated at q ± h e_i and compared with the
// analytic columns of every body at q:
//   translational: (p(q + h e_i) − p(q − h e_i)) / 2h
//   rotational:    log(R(q + h e_i) R(q − h e_i)ᵀ) / 2h   (world axes)
//   point on body: the same for p_WQ = X_WB p_BQ with a seeded random p_BQ per body
//   centre of mass:(c(q + h e_i) − c(q − h e_i)) / 2h
#include "model/kinematics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

namespace motif::test {

/// Uniform in the position limits; continuous joints (infinite limits) in [−π, π].
inline Eigen::VectorXd RandomConfiguration(const Model& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.nq());
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    double lo = c.lower, hi = c.upper;
    if (!std::isfinite(lo) || !std::isfinite(hi)) lo = -M_PI, hi = M_PI;
    q[i] = lo + u(rng) * (hi - lo);
  }
  return q;
}

/// Rotation vector (axis · angle) of R.
inline Vec3 RotationLog(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

struct FdOptions {
  double h = 1e-6;     ///< central-difference step (rad or m)
  double tol = 1e-7;   ///< absolute tolerance on every Jacobian entry
};

/// Checks BodyJacobian, PointJacobian, RotationalJacobian, AddPointJacobianTransposeTimes and
/// CenterOfMassJacobian of every body of `model` at q against central differences of
/// ForwardKinematics. `rng` draws the points fixed on the bodies and the test forces.
/// Returns the largest difference seen (for the log).
inline double ExpectJacobiansMatchFiniteDifferences(const Model& model, const Eigen::VectorXd& q, std::mt19937& rng,
                                                    const FdOptions& opt = {}) {
  const int nb = model.num_bodies(), nq = model.nq();
  std::uniform_real_distribution<double> u(-0.3, 0.3);

  // Analytic quantities at q.
  Data data(model);
  ForwardKinematics(model, data, q);
  std::vector<Vec3> p_BQ(nb);
  std::vector<Eigen::MatrixXd> J_body(nb, Eigen::MatrixXd(6, nq)), J_point(nb, Eigen::MatrixXd(3, nq));
  for (int b = 0; b < nb; ++b) {
    p_BQ[b] = Vec3(u(rng), u(rng), u(rng));
    BodyJacobian(model, data, b, J_body[b]);
    PointJacobian(model, data, b, data.X_WB[b] * p_BQ[b], J_point[b]);

    // The pieces agree with each other exactly (same formulas).
    Eigen::MatrixXd Jv(3, nq), Jw(3, nq);
    PointJacobian(model, data, b, data.X_WB[b].translation(), Jv);
    RotationalJacobian(model, data, b, Jw);
    EXPECT_LE((J_body[b].topRows<3>() - Jv).cwiseAbs().maxCoeff(), 1e-15) << model.body(b).name;
    EXPECT_LE((J_body[b].bottomRows<3>() - Jw).cwiseAbs().maxCoeff(), 1e-15) << model.body(b).name;

    // Jᵀ f without forming J.
    const Vec3 f(u(rng), u(rng), u(rng));
    Eigen::VectorXd g = Eigen::VectorXd::Constant(nq, 0.5);
    AddPointJacobianTransposeTimes(model, data, b, data.X_WB[b] * p_BQ[b], f, -2.0, g);
    const Eigen::VectorXd expected = Eigen::VectorXd::Constant(nq, 0.5) - 2.0 * J_point[b].transpose() * f;
    EXPECT_LE((g - expected).cwiseAbs().maxCoeff(), 1e-12) << model.body(b).name;
  }
  Eigen::MatrixXd J_com(3, nq);
  CenterOfMassJacobian(model, data, J_com);

  double worst = 0.0;
  // moves[b][i]: coordinate i is on the path root → b (directly or through a mimic joint).
  std::vector<std::vector<bool>> moves(nb, std::vector<bool>(nq, false));
  for (int b = 0; b < nb; ++b)
    for (int s : model.support(b)) moves[b][model.body(s).joint.q_index] = true;
  auto check = [&](const auto& analytic, const auto& numeric, const std::string& what, int b, int i) {
    for (int r = 0; r < analytic.size(); ++r) {
      const double err = std::abs(analytic[r] - numeric[r]);
      worst = std::max(worst, err);
      // A coordinate that does not move the body has an exactly zero column.
      if (!moves[b][i] && (analytic[r] != 0.0 || numeric[r] != 0.0))
        ADD_FAILURE() << what << " column " << i << " (" << model.coordinate(i).name << ") row " << r
                      << ": the coordinate does not move the body, expected exactly 0, got " << analytic[r]
                      << " (central difference " << numeric[r] << ")";
      EXPECT_LE(err, opt.tol) << what << " column " << i << " (" << model.coordinate(i).name << ") row " << r
                              << ": analytic " << analytic[r] << ", central difference " << numeric[r];
    }
  };

  Data plus(model), minus(model);
  for (int i = 0; i < nq; ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp[i] += opt.h;
    qm[i] -= opt.h;
    ForwardKinematics(model, plus, qp);
    ForwardKinematics(model, minus, qm);
    for (int b = 0; b < nb; ++b) {
      const std::string& name = model.body(b).name;
      const Iso3& Xp = plus.X_WB[b];
      const Iso3& Xm = minus.X_WB[b];
      const Vec3 v = (Xp.translation() - Xm.translation()) / (2 * opt.h);
      // Bit-identical rotations (the coordinate does not move the body) have ω = 0 exactly;
      // R Rᵀ in floating point would be identity only up to rounding.
      const Vec3 w = Xp.linear() == Xm.linear()
                         ? Vec3::Zero()
                         : Vec3(RotationLog(Xp.linear() * Xm.linear().transpose()) / (2 * opt.h));
      check(Vec3(J_body[b].col(i).head<3>()), v, "translational Jacobian of '" + name + "'", b, i);
      check(Vec3(J_body[b].col(i).tail<3>()), w, "rotational Jacobian of '" + name + "'", b, i);
      const Vec3 vq = (Xp * p_BQ[b] - Xm * p_BQ[b]) / (2 * opt.h);
      check(Vec3(J_point[b].col(i)), vq, "point Jacobian on '" + name + "'", b, i);
    }
    const Vec3 vc = (CenterOfMass(model, plus) - CenterOfMass(model, minus)) / (2 * opt.h);
    // The COM column of a coordinate is exactly zero only if no massive body moves with it;
    // don't demand bit-exact zeros there (the mass-weighted sum reorders rounding).
    for (int r = 0; r < 3; ++r) {
      const double err = std::abs(J_com(r, i) - vc[r]);
      worst = std::max(worst, err);
      EXPECT_LE(err, opt.tol) << "COM Jacobian column " << i << " (" << model.coordinate(i).name << ") row " << r
                              << ": analytic " << J_com(r, i) << ", central difference " << vc[r];
    }
  }
  return worst;
}

/// Runs ExpectJacobiansMatchFiniteDifferences in `count` seeded random configurations.
inline void ExpectJacobiansMatchInRandomConfigurations(const Model& model, unsigned seed, int count,
                                                       const FdOptions& opt = {}) {
  std::mt19937 rng(seed);
  double worst = 0.0;
  for (int k = 0; k < count; ++k) {
    SCOPED_TRACE("random configuration " + std::to_string(k) + " (seed " + std::to_string(seed) + ")");
    const Eigen::VectorXd q = RandomConfiguration(model, rng);
    worst = std::max(worst, ExpectJacobiansMatchFiniteDifferences(model, q, rng, opt));
  }
  ::testing::Test::RecordProperty("max_fd_error", std::to_string(worst));
  std::printf("[          ] %s: %d bodies, %d coordinates, largest |analytic - FD| = %.3g\n", model.name().c_str(),
              model.num_bodies(), model.nq(), worst);
}

}  // namespace motif::test
