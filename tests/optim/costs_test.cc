// Every optimisation cost term's gradient against central finite differences, on the bundled
// humanoid in the stack-with-obstacle scene (the cup attached to the left hand).
#include "model/body_schema.h"
#include "model/collision.h"
#include "model/error.h"
#include "model/scene.h"
#include "solver/optim/costs.h"

#include <gtest/gtest.h>

#include <random>

namespace motif::opt {
namespace {

struct Fixture {
  Model model;
  Scene scene;
  LinkedObjects links{2, 0.1, 0.05};
  Eigen::VectorXd q0;
  Fixture() : model(LoadUrdf(DefaultRobotPath())) {
    scene = LoadScene(SceneDirectory() + "/stack_obstacle.json");
    AddScene(model, scene);
    q0 = SceneStartConfiguration(model, scene);
    Data d(model);
    ForwardKinematics(model, d, q0);
    Attach(model, d, "cup_red", "left_grasp");
    links.Update(model);
  }
};

Eigen::VectorXd RandomNear(const Model& model, const Eigen::VectorXd& q, double spread, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-spread, spread);
  Eigen::VectorXd out = q;
  for (int i = 0; i < q.size(); ++i) out[i] += u(rng);
  ClampToLimits(model, out);
  return out;
}

double StateValue(StateTerm& term, const Model& model, const LinkedObjects& links, const Eigen::VectorXd& q, int t,
                  int T) {
  Data d(model);
  ForwardKinematics(model, d, q);
  return term.Evaluate(State{model, d, &links, t, T, 0.01}, nullptr);
}

// Max relative error of the analytic state gradient vs central differences.
// h: the collision distances come from GJK with a 1e-9 m tolerance, which a 1e-6 step would
// amplify to 1e-3 of noise; they use a larger step.
double StateGradientError(StateTerm& term, const Model& model, const LinkedObjects& links, const Eigen::VectorXd& q,
                          int t, int T, double* value = nullptr, double h = 1e-6) {
  Data d(model);
  ForwardKinematics(model, d, q);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(model.nq());
  const double f = term.Evaluate(State{model, d, &links, t, T, 0.01}, &g);
  if (value) *value = f;
  Eigen::VectorXd fd(model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    fd[i] = (StateValue(term, model, links, qp, t, T) - StateValue(term, model, links, qm, t, T)) / (2 * h);
  }
  return (g - fd).cwiseAbs().maxCoeff() / (1e-8 + fd.cwiseAbs().maxCoeff());
}

TaskStatistics SomeStatistics(int d, std::mt19937& rng) {
  TaskStatistics s;
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (int k = 0; k < 5; ++k) {
    s.time.push_back(k / 4.0);
    Eigen::MatrixXd A = Eigen::MatrixXd::Random(d, d) * 0.05;
    s.covariance.push_back(A * A.transpose() + 1e-3 * Eigen::MatrixXd::Identity(d, d));
  }
  s.mean = Eigen::MatrixXd(5, d);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < d; ++j) s.mean(k, j) = u(rng);
  return s;
}

TEST(CostGradients, Imitation) {
  Fixture f;
  std::mt19937 rng(11);
  auto task = std::make_shared<PositionTask>("L1_in_L2", BodyRef::Linked(0), BodyRef::Linked(1), BodyRef::Linked(1));
  ImitationTerm term(TaskStack({task}), SomeStatistics(3, rng));
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = RandomNear(f.model, f.q0, 0.3, rng);
    const int t = trial * 7;
    double v = 0;
    EXPECT_LT(StateGradientError(term, f.model, f.links, q, t, 30, &v), 1e-6) << "trial " << trial;
    EXPECT_GT(v, 0.0);
  }
}

TEST(CostGradients, ImitationWithPolarAnglesWrapped) {
  Fixture f;
  std::mt19937 rng(12);
  auto task = std::make_shared<PolarTask>("L1_axis_in_L2", BodyRef::Linked(0), BodyRef::Linked(1), Vec3::UnitZ());
  TaskStatistics s = SomeStatistics(2, rng);
  s.mean.col(0).array() += 0.6;  // θ away from the pole
  s.wrap = {false, true};
  ImitationTerm term(TaskStack({task}), s);
  int used = 0;
  for (int trial = 0; trial < 20 && used < 5; ++trial) {
    const Eigen::VectorXd q = RandomNear(f.model, f.q0, 0.5, rng);
    Data d(f.model);
    ForwardKinematics(f.model, d, q);
    Eigen::VectorXd x(2);
    task->Value(f.model, d, &f.links, x);
    if (x[0] < 0.1) continue;  // φ meaningless at the pole
    ++used;
    EXPECT_LT(StateGradientError(term, f.model, f.links, q, 10, 20), 1e-5) << "trial " << trial;
  }
  EXPECT_GE(used, 3);
}

TEST(CostGradients, FinalTargetOnlyAtTheEnd) {
  Fixture f;
  std::mt19937 rng(13);
  auto task = std::make_shared<PositionTask>("L1_in_L2", BodyRef::Linked(0), BodyRef::Linked(1), BodyRef::Linked(1));
  FinalTargetTerm term(TaskStack({task}), Eigen::Vector3d(0, 0, 0.12), Eigen::Vector3d(0.01, 0.01, 0.005));
  const Eigen::VectorXd q = RandomNear(f.model, f.q0, 0.3, rng);
  EXPECT_EQ(StateValue(term, f.model, f.links, q, 5, 30), 0.0);
  double v = 0;
  EXPECT_LT(StateGradientError(term, f.model, f.links, q, 30, 30, &v), 1e-6);
  EXPECT_GT(v, 0.0);
}

TEST(CostGradients, CollisionCarriedCupVsObstacleAndSelf) {
  Fixture f;
  std::mt19937 rng(14);
  auto cmodel = std::make_shared<CollisionModel>(f.model);
  std::vector<int> all(cmodel->num_pairs());
  for (int i = 0; i < cmodel->num_pairs(); ++i) all[i] = i;
  CollisionTerm term(cmodel, all, 0.15);
  int active = 0;
  for (int trial = 0; trial < 30 && active < 6; ++trial) {
    const Eigen::VectorXd q = RandomNear(f.model, f.q0, 0.4, rng);
    Data d(f.model);
    ForwardKinematics(f.model, d, q);
    CollisionData cd(*cmodel);
    int closest = -1;
    const double dmin = MinimumDistance(*cmodel, d, cd, &closest);
    if (dmin < 0.005) continue;  // penetration depths are not smooth enough for a finite-difference check
    double v = 0;
    const double err = StateGradientError(term, f.model, f.links, q, 3, 30, &v, 1e-5);
    if (v <= 0) continue;  // nothing within the margin
    ++active;
    EXPECT_LT(err, 1e-4) << "trial " << trial << " cost " << v << " closest " << dmin << " pair "
                         << f.model.body(cmodel->pairs()[closest].body_a).name << "-"
                         << f.model.body(cmodel->pairs()[closest].body_b).name;
  }
  EXPECT_GE(active, 3);
}

TEST(CostGradients, JointLimits) {
  Fixture f;
  JointLimitTerm term(f.model, 0.2);
  // Push every joint near one of its limits.
  Eigen::VectorXd q = f.q0;
  for (int i = 0; i < f.model.nq(); ++i) {
    const Coordinate& c = f.model.coordinate(i);
    if (!std::isfinite(c.lower) || !std::isfinite(c.upper)) continue;
    q[i] = (i % 2) ? c.lower + 0.07 * (c.upper - c.lower) : c.upper - 0.13 * (c.upper - c.lower);
  }
  double v = 0;
  EXPECT_LT(StateGradientError(term, f.model, f.links, q, 0, 10, &v), 1e-6);
  EXPECT_GT(v, 0.0);
  // Mid-range: zero cost.
  EXPECT_EQ(StateValue(term, f.model, f.links, NeutralConfiguration(f.model), 0, 10), 0.0);
}

TEST(CostGradients, Smoothness) {
  std::mt19937 rng(15);
  const int nq = 6, T = 12;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Random(nq, T + 1);
  Eigen::VectorXd w(nq);
  w << 1, 2, 0.5, 1, 0, 3;
  SmoothnessTerm term(w);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nq, T + 1);
  term.Evaluate(Q, 0.02, &G);
  const double h = 1e-6;
  double err = 0;
  for (int t = 0; t <= T; ++t)
    for (int i = 0; i < nq; ++i) {
      Eigen::MatrixXd Qp = Q, Qm = Q;
      Qp(i, t) += h;
      Qm(i, t) -= h;
      const double fd = (term.Evaluate(Qp, 0.02, nullptr) - term.Evaluate(Qm, 0.02, nullptr)) / (2 * h);
      err = std::max(err, std::abs(fd - G(i, t)) / (1 + std::abs(fd)));
    }
  EXPECT_LT(err, 1e-6);
}

TEST(CostInput, BadStatisticsAndMarginsThrow) {
  auto task = std::make_shared<PositionTask>("p", BodyRef::Of(1), BodyRef::World(), BodyRef::World());
  TaskStatistics s;
  s.time = {0, 1};
  s.mean = Eigen::MatrixXd::Zero(2, 2);  // 2 components for a 3-D task
  s.covariance = {Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(2, 2)};
  EXPECT_THROW(ImitationTerm(TaskStack({task}), s), InputError);
  EXPECT_THROW(FinalTargetTerm(TaskStack({task}), Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 1)), InputError);
  Fixture f;
  auto cmodel = std::make_shared<CollisionModel>(f.model);
  EXPECT_THROW(CollisionTerm(cmodel, {0}, 0.0), InputError);
  EXPECT_THROW(CollisionTerm(cmodel, {cmodel->num_pairs()}, 0.1), InputError);
}

}  // namespace
}  // namespace motif::opt
