// IK step of eq. (4): pseudo-inverse, null space, secondary gradient, limits.
#include "solver/ik.h"

#include "model/error.h"
#include "model/tasks.h"
#include "solver/secondary_cost.h"
#include "tests/solver/test_models.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <random>

namespace motif {
namespace {

using test::PlanarArm;

// A model with n unlimited joints (a chain of revolute joints about z), only for the sizes.
Model Unlimited(int n) {
  Model model;
  int parent = 0;
  for (int k = 0; k < n; ++k) {
    Body b;
    b.name = "b" + std::to_string(k);
    b.parent = parent;
    b.joint.name = "j" + std::to_string(k);
    b.joint.type = JointType::kContinuous;
    b.joint.axis = Vec3::UnitZ();
    parent = model.AddBody(b);
  }
  return model;
}

Eigen::MatrixXd ExplicitPinv(const Eigen::MatrixXd& J, const Eigen::VectorXd& winv, double lambda) {
  const Eigen::MatrixXd Wi = winv.asDiagonal();
  const Eigen::MatrixXd A = J * Wi * J.transpose() + lambda * Eigen::MatrixXd::Identity(J.rows(), J.rows());
  return Wi * J.transpose() * A.inverse();
}

TEST(IkStep, PseudoInverseAndStepMatchEquationFour) {
  std::mt19937 rng(7);
  std::normal_distribution<double> N(0.0, 1.0);
  const int n = 9, m = 5;
  const Model model = Unlimited(n);
  for (double lambda : {0.0, 1e-3, 0.1}) {
    IkOptions opt;
    opt.damping = lambda;
    opt.null_space_gain = 2.0;
    opt.weights = Eigen::VectorXd::NullaryExpr(n, [&] { return 0.5 + std::abs(N(rng)); });
    IkSolver ik(model, opt);
    ik.Resize(m);
    const Eigen::MatrixXd J = Eigen::MatrixXd::NullaryExpr(m, n, [&] { return N(rng); });
    const Eigen::VectorXd e = Eigen::VectorXd::NullaryExpr(m, [&] { return N(rng); });
    const Eigen::VectorXd g = Eigen::VectorXd::NullaryExpr(n, [&] { return N(rng); });
    const Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
    const double dt = 0.01;
    Eigen::VectorXd dq(n);
    ik.Solve(q, J, e, g, dt, dq);

    const Eigen::VectorXd winv = opt.weights.cwiseInverse();
    const Eigen::MatrixXd P = ExplicitPinv(J, winv, lambda);
    Eigen::MatrixXd Pik(n, m);
    ik.PseudoInverse(J, Pik);
    EXPECT_LT((Pik - P).norm(), 1e-10 * (1.0 + P.norm())) << "lambda " << lambda;

    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
    const Eigen::VectorXd expected = P * e - opt.null_space_gain * dt * (I - P * J) * winv.asDiagonal() * g;
    EXPECT_LT((dq - expected).norm(), 1e-10 * (1.0 + expected.norm())) << "lambda " << lambda;
    EXPECT_EQ(ik.scale(), 1.0);
    EXPECT_EQ(ik.num_saturated(), 0);

    // J (I − J#J) = λ A⁻¹ J: zero without damping, and tiny for a small damping.
    const Eigen::MatrixXd JN = J * (I - P * J);
    const Eigen::MatrixXd A = J * winv.asDiagonal() * J.transpose() + lambda * Eigen::MatrixXd::Identity(m, m);
    EXPECT_LT((JN - lambda * A.inverse() * J).norm(), 1e-10) << "lambda " << lambda;
    if (lambda == 0.0) {
      EXPECT_LT(JN.norm(), 1e-12);
    }
  }
}

TEST(IkStep, NullSpaceOfTheDampedInverseIsNearlyExact) {
  // The default damping on a real task Jacobian: ‖J(I − J#J)‖ relative to ‖J‖.
  const Model model = PlanarArm(4);
  Data data(model);
  const PositionTask task("p", BodyRef::Of(model.BodyIndex("effector")), BodyRef::World(), BodyRef::World(), "xy");
  std::mt19937 rng(3);
  IkSolver ik(model);
  ik.Resize(2);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = test::RandomConfiguration(model, rng, 0.2);
    ForwardKinematics(model, data, q);
    Eigen::VectorXd x(2);
    Eigen::MatrixXd J(2, model.nq());
    task.Compute(model, data, nullptr, x, J);
    Eigen::VectorXd dq(model.nq());
    ik.Solve(q, J, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(model.nq()), 0.01, dq);
    Eigen::MatrixXd P(model.nq(), 2);
    ik.PseudoInverse(J, P);
    const Eigen::MatrixXd JN = J * (Eigen::MatrixXd::Identity(model.nq(), model.nq()) - P * J);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
    const double smin = svd.singularValues().minCoeff();
    EXPECT_LT(JN.norm(), 1.5 * ik.options().damping / smin) << "trial " << trial;
  }
}

TEST(IkStep, SecondaryGradientMovesPostureNotTask) {
  // A 4-link planar arm holding its tip position (2 rows): a posture gradient pulling every
  // joint towards +0.8 moves the joints but not the tip (to first order).
  const Model model = PlanarArm(4);
  Data data(model);
  const PositionTask task("p", BodyRef::Of(model.BodyIndex("effector")), BodyRef::World(), BodyRef::World(), "xy");
  IkOptions opt;
  opt.damping = 1e-8;
  opt.null_space_gain = 1.0;
  IkSolver ik(model, opt);
  ik.Resize(2);
  Eigen::VectorXd q(4);
  q << 0.3, 0.5, -0.4, 0.2;
  const Eigen::VectorXd q_pref = Eigen::VectorXd::Constant(4, 0.8);
  Eigen::VectorXd x0(2), x(2), dq(4);
  Eigen::MatrixXd J(2, 4);
  ForwardKinematics(model, data, q);
  task.Value(model, data, nullptr, x0);
  const Eigen::VectorXd q_start = q;
  ForwardKinematics(model, data, q);
  task.Compute(model, data, nullptr, x, J);
  // One step without task feedback, for shrinking gains: J δq = 0 and the task moves only to
  // second order (|Δx| ∝ |δq|²).
  double last_dx = 0.0, last_dq = 0.0;
  for (double dt : {1e-2, 1e-3}) {
    ik.Solve(q, J, Eigen::VectorXd::Zero(2), q - q_pref, dt, dq);
    EXPECT_LT((J * dq).norm(), 1e-7 * dq.norm());
    Eigen::VectorXd xn(2);
    ForwardKinematics(model, data, q + dq);
    task.Value(model, data, nullptr, xn);
    const double dx = (xn - x0).norm();
    EXPECT_LT(dx, 2.0 * dq.squaredNorm());
    if (last_dq > 0.0) {
      EXPECT_NEAR(dq.norm() / last_dq, 0.1, 1e-9);
      EXPECT_NEAR(dx / last_dx, 0.01, 2e-3);
    }
    last_dx = dx;
    last_dq = dq.norm();
  }
  const double dt = 0.01;
  // The task is unchanged only to first order: with feedback (e = x0 − x) it is held exactly.
  q = q_start;
  for (int k = 0; k < 200; ++k) {
    ForwardKinematics(model, data, q);
    task.Compute(model, data, nullptr, x, J);
    const Eigen::VectorXd e = x0 - x;
    ik.Solve(q, J, e, q - q_pref, dt, dq);
    q += dq;
  }
  ForwardKinematics(model, data, q);
  task.Value(model, data, nullptr, x);
  EXPECT_GT((q - q_start).norm(), 0.2);
  EXPECT_LT((x - x0).norm(), 1e-7);
}

TEST(IkStep, VelocityScalingKeepsTheDirection) {
  const Model model = PlanarArm(3, 0.5, 2.8, /*velocity=*/1.0);
  Data data(model);
  const PositionTask task("p", BodyRef::Of(model.BodyIndex("effector")), BodyRef::World(), BodyRef::World(), "xy");
  IkSolver ik(model);
  ik.Resize(2);
  Eigen::VectorXd q(3);
  q << 0.2, 0.7, 0.6;
  ForwardKinematics(model, data, q);
  Eigen::VectorXd x(2), dq(3), dq_free(3);
  Eigen::MatrixXd J(2, 3);
  task.Compute(model, data, nullptr, x, J);
  const Eigen::VectorXd e(Eigen::Vector2d(0.3, -0.2));
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3);
  IkOptions free_opt;
  free_opt.velocity_limits = false;
  IkSolver free_ik(model, free_opt);
  free_ik.Resize(2);
  free_ik.Solve(q, J, e, zero, 0.01, dq_free);
  ik.Solve(q, J, e, zero, 0.01, dq);
  ASSERT_LT(ik.scale(), 1.0);
  EXPECT_GE(ik.scale_joint(), 0);
  EXPECT_LE(dq.cwiseAbs().maxCoeff(), 1.0 * 0.01 + 1e-15);
  EXPECT_NEAR(dq.cwiseAbs().maxCoeff(), 0.01, 1e-12);
  EXPECT_LT((dq - ik.scale() * dq_free).norm(), 1e-12);
  EXPECT_EQ(ik.num_saturated(), 0);
  EXPECT_EQ(ik.num_clamped(), 0);
}

TEST(IkStep, SaturatedJointHandsItsShareToTheOthers) {
  // Joint 1 sits just inside its upper limit and the task step would push it over: it is fixed
  // at the limit and the other joints realise the task step instead.
  const Model model = PlanarArm(4, 0.5, /*limit=*/1.0, /*velocity=*/100.0);
  Data data(model);
  const PositionTask task("p", BodyRef::Of(model.BodyIndex("effector")), BodyRef::World(), BodyRef::World(), "xy");
  IkOptions opt;
  opt.damping = 1e-10;
  IkSolver ik(model, opt);
  ik.Resize(2);
  Eigen::VectorXd q(4);
  q << 0.999, 0.3, 0.3, 0.3;
  ForwardKinematics(model, data, q);
  Eigen::VectorXd x(2), dq(4);
  Eigen::MatrixXd J(2, 4);
  task.Compute(model, data, nullptr, x, J);
  // A small step that turns the arm counter-clockwise (needs joint 1 to increase).
  const Eigen::Vector2d tangent(-x.y(), x.x());
  const Eigen::VectorXd e = 0.02 * tangent.normalized();
  ik.Solve(q, J, e, Eigen::VectorXd::Zero(4), 0.01, dq);
  EXPECT_EQ(ik.num_saturated(), 1);
  EXPECT_EQ(ik.saturation()[0], static_cast<signed char>(Saturation::kUpperPosition));
  EXPECT_NEAR(q[0] + dq[0], 1.0, 1e-15);
  EXPECT_EQ(ik.winv()[0], 0.0);
  EXPECT_LT((J * dq - e).norm(), 1e-6 * e.norm());  // the task step is still realised
  EXPECT_EQ(ik.num_clamped(), 0);
  const Eigen::VectorXd qn = q + dq;
  for (int i = 0; i < 4; ++i) {
    EXPECT_LE(qn[i], 1.0);
    EXPECT_GE(qn[i], -1.0);
  }
}

TEST(IkStep, JointLimitCostGradientAndHessianMatchFiniteDifferences) {
  const Model model = PlanarArm(4, 0.5, 1.0);
  Data data(model);
  JointLimitCost cost(model, 0.2, 2.0);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
    ForwardKinematics(model, data, q);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(4);
    cost.Evaluate(model, data, g);
    const double h = 1e-6;
    for (int i = 0; i < 4; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      Eigen::VectorXd gp = Eigen::VectorXd::Zero(4), gm = Eigen::VectorXd::Zero(4);
      ForwardKinematics(model, data, qp);
      const double Hp = cost.Evaluate(model, data, gp);
      ForwardKinematics(model, data, qm);
      const double Hm = cost.Evaluate(model, data, gm);
      EXPECT_NEAR(g[i], (Hp - Hm) / (2 * h), 1e-6);
      ForwardKinematics(model, data, q);
      Eigen::VectorXd Hv = Eigen::VectorXd::Zero(4);
      cost.AddHessianTimes(model, data, Eigen::VectorXd::Unit(4, i), Hv);
      EXPECT_NEAR(Hv[i], (gp[i] - gm[i]) / (2 * h), 1e-4);
      // The Hessian is diagonal: its column i has no other entry, and the diagonal form agrees.
      for (int k = 0; k < 4; ++k)
        if (k != i) EXPECT_EQ(Hv[k], 0.0);
      Eigen::VectorXd diag = Eigen::VectorXd::Zero(4);
      ASSERT_TRUE(cost.AddHessianDiagonal(model, data, diag));
      EXPECT_DOUBLE_EQ(diag[i], Hv[i]);
    }
  }
}

TEST(IkStep, BadInputThrows) {
  const Model model = PlanarArm(3, 0.5, 1.0);
  IkOptions bad;
  bad.weights = Eigen::VectorXd::Ones(2);
  EXPECT_THROW(IkSolver(model, bad), InputError);
  bad.weights = Eigen::Vector3d(1.0, 0.0, 1.0);
  EXPECT_THROW(IkSolver(model, bad), InputError);
  IkOptions neg;
  neg.damping = -1.0;
  EXPECT_THROW(IkSolver(model, neg), InputError);
  IkSolver ik(model);
  ik.Resize(2);
  Eigen::VectorXd dq(3);
  const Eigen::MatrixXd J = Eigen::MatrixXd::Ones(2, 3);
  const Eigen::VectorXd e = Eigen::VectorXd::Zero(2), g = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(ik.Solve(Eigen::Vector3d(1.5, 0, 0), J, e, g, 0.01, dq), InputError);  // outside limits
  EXPECT_THROW(ik.Solve(Eigen::Vector3d::Zero(), Eigen::MatrixXd::Ones(3, 3), e, g, 0.01, dq), InputError);
  EXPECT_THROW(ik.Solve(Eigen::Vector3d::Zero(), J, e, g, 0.0, dq), InputError);
  EXPECT_THROW(JointLimitCost(model, 0.0), InputError);
}

}  // namespace
}  // namespace motif
