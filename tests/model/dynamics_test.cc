// Inverse dynamics (model/dynamics.h) against finite differences of the energies, on the
// bundled humanoid (prismatic planar base, revolute arms, mimic gripper fingers) carrying a cup.
#include "model/dynamics.h"

#include "model/body_schema.h"
#include "model/error.h"
#include "model/kinematics.h"
#include "model/scene.h"

#include <gtest/gtest.h>

#include <random>

namespace motif {
namespace {

const Vec3 kGravity(0.0, 0.0, -9.81);

struct Fixture {
  Model model;
  Eigen::VectorXd q0;
};

// The humanoid of stack_left with cup_red hanging below its left grasp frame.
Fixture Load() {
  Fixture f{LoadUrdf(DefaultRobotPath()), {}};
  const Scene scene = LoadScene(SceneDirectory() + "/stack_left.json");
  AddScene(f.model, scene);
  f.q0 = SceneStartConfiguration(f.model, scene);
  Data data(f.model);
  ForwardKinematics(f.model, data, f.q0);
  Attach(f.model, data, f.model.BodyIndex("cup_red"), f.model.BodyIndex("left_grasp"));
  return f;
}

Eigen::VectorXd RandomConfiguration(const Model& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    std::uniform_real_distribution<double> u(std::max(c.lower, -3.0), std::min(c.upper, 3.0));
    q[i] = u(rng);
  }
  return q;
}

Eigen::VectorXd RandomVector(int n, std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = g(rng);
  return v;
}

double Potential(const Model& model, const Eigen::VectorXd& q) {
  Data d(model);
  ForwardKinematics(model, d, q);
  return PotentialEnergy(model, d, kGravity);
}

double Kinetic(const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  Data d(model);
  ForwardKinematics(model, d, q);
  return KineticEnergy(model, d, v);
}

// M(q) from the kinetic energy by polarisation: M_ij = T(e_i + e_j) − T(e_i) − T(e_j).
Eigen::MatrixXd MassFromEnergy(const Model& model, const Eigen::VectorXd& q) {
  const int n = model.nq();
  Data d(model);
  ForwardKinematics(model, d, q);
  Eigen::MatrixXd M(n, n);
  Eigen::VectorXd Ti(n);
  for (int i = 0; i < n; ++i) Ti[i] = KineticEnergy(model, d, Eigen::VectorXd::Unit(n, i));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) {
        M(i, i) = 2.0 * Ti[i];
        continue;
      }
      M(i, j) = KineticEnergy(model, d, Eigen::VectorXd::Unit(n, i) + Eigen::VectorXd::Unit(n, j)) - Ti[i] - Ti[j];
    }
  return M;
}

Eigen::MatrixXd MassFromInverseDynamics(const Model& model, const Eigen::VectorXd& q) {
  const int n = model.nq();
  Data d(model);
  ForwardKinematics(model, d, q);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i) M.col(i) = InverseDynamics(model, d, zero, Eigen::VectorXd::Unit(n, i), Vec3::Zero());
  return M;
}

// G(q) = ∂V/∂q by central differences.
TEST(Dynamics, GravityTorquesAreTheGradientOfThePotential) {
  Fixture f = Load();
  std::mt19937 rng(11);
  const double h = 1e-6;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(f.model, rng);
    Data d(f.model);
    ForwardKinematics(f.model, d, q);
    const Eigen::VectorXd G = GravityTorques(f.model, d, kGravity);
    Eigen::VectorXd fd(f.model.nq());
    for (int i = 0; i < f.model.nq(); ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      fd[i] = (Potential(f.model, qp) - Potential(f.model, qm)) / (2 * h);
    }
    EXPECT_LT((G - fd).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, fd.cwiseAbs().maxCoeff())) << "trial " << trial;
    EXPECT_GT(G.cwiseAbs().maxCoeff(), 1.0);  // the arms' weight: not a trivially zero result
  }
}

// The acceleration part of τ is M(q) q̈ with the M of the kinetic energy, symmetric and
// positive definite.
TEST(Dynamics, InertiaMatchesTheKineticEnergy) {
  Fixture f = Load();
  std::mt19937 rng(12);
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(f.model, rng);
    const Eigen::MatrixXd M = MassFromInverseDynamics(f.model, q);
    const Eigen::MatrixXd Me = MassFromEnergy(f.model, q);
    EXPECT_LT((M - Me).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, Me.cwiseAbs().maxCoeff())) << "trial " << trial;
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-9 * M.cwiseAbs().maxCoeff());
  }
}

// The velocity part c(q, q̇) = τ(q, q̇, 0) − G(q) is Lagrange's  Ṁ q̇ − ∂T/∂q, both by central
// differences: Ṁ q̇ ≈ (M(q + h q̇) − M(q − h q̇)) q̇ / 2h, (∂T/∂q)_i ≈ (T(q + h e_i) − T(q − h e_i)) / 2h.
TEST(Dynamics, VelocityTermsMatchLagrange) {
  Fixture f = Load();
  std::mt19937 rng(13);
  const double h = 1e-5;
  const int n = f.model.nq();
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(f.model, rng);
    const Eigen::VectorXd v = RandomVector(n, rng);
    Data d(f.model);
    ForwardKinematics(f.model, d, q);
    const Eigen::VectorXd c =
        InverseDynamics(f.model, d, v, Eigen::VectorXd::Zero(n), kGravity) - GravityTorques(f.model, d, kGravity);
    const Eigen::VectorXd Mdot_v =
        (MassFromEnergy(f.model, q + h * v) - MassFromEnergy(f.model, q - h * v)) * v / (2 * h);
    Eigen::VectorXd dT(n);
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      dT[i] = (Kinetic(f.model, qp, v) - Kinetic(f.model, qm, v)) / (2 * h);
    }
    const Eigen::VectorXd expected = Mdot_v - dT;
    EXPECT_LT((c - expected).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, expected.cwiseAbs().maxCoeff()))
        << "trial " << trial;
    EXPECT_GT(c.cwiseAbs().maxCoeff(), 0.1);
  }
}

// Energy balance along q(t) = q + v t + ½ a t²: the power τ(q, v, a)ᵀ v is d(T + V)/dt at t = 0.
TEST(Dynamics, PowerBalance) {
  Fixture f = Load();
  std::mt19937 rng(14);
  const double h = 1e-5;
  const int n = f.model.nq();
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(f.model, rng);
    const Eigen::VectorXd v = RandomVector(n, rng), a = RandomVector(n, rng);
    Data d(f.model);
    ForwardKinematics(f.model, d, q);
    const double power = InverseDynamics(f.model, d, v, a, kGravity).dot(v);
    auto energy = [&](double t) {
      const Eigen::VectorXd qt = q + v * t + 0.5 * a * t * t, vt = v + a * t;
      return Kinetic(f.model, qt, vt) + Potential(f.model, qt);
    };
    const double dE = (energy(h) - energy(-h)) / (2 * h);
    EXPECT_NEAR(power, dE, 1e-5 * std::max(1.0, std::abs(dE))) << "trial " << trial;
  }
}

// A carried object loads its carrier: the cup's weight appears in the shoulder's gravity torque.
TEST(Dynamics, CarriedObjectIsPartOfTheLoad) {
  Fixture f = Load();
  Data d(f.model);
  ForwardKinematics(f.model, d, f.q0);
  const Eigen::VectorXd with = GravityTorques(f.model, d, kGravity);
  const int cup = f.model.BodyIndex("cup_red");
  Detach(f.model, d, cup);
  ForwardKinematics(f.model, d, f.q0);
  const Eigen::VectorXd without = GravityTorques(f.model, d, kGravity);
  const int shoulder = f.model.CoordinateIndex("left_shoulder_pitch");
  EXPECT_GT(std::abs(with[shoulder] - without[shoulder]), 0.05);
  // An object standing on the table loads no joint.
  const int right = f.model.CoordinateIndex("right_shoulder_pitch");
  EXPECT_NEAR(with[right], without[right], 1e-12);
}

TEST(Dynamics, BadSizes) {
  Fixture f = Load();
  Data d(f.model);
  ForwardKinematics(f.model, d, f.q0);
  EXPECT_THROW(InverseDynamics(f.model, d, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(f.model.nq()), kGravity),
               InputError);
  DynamicsData dyn(f.model);
  Eigen::VectorXd tau(3);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(f.model.num_bodies());
  EXPECT_THROW(InverseDynamicsBodies(f.model, d, nullptr, z, z, kGravity, dyn, tau), InputError);
}

}  // namespace
}  // namespace motif
