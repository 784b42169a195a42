// Every cost term's gradient (the optimiser's terms and the null-space costs, all activation ∘
// residual) against central finite differences in one parameterised test, on the bundled
// humanoid in the stack-with-obstacle scene (the cup attached to the left hand); the barrier
// and the distance residual's rows on their own.
#include "model/body_schema.h"
#include "model/collision.h"
#include "model/error.h"
#include "model/scene.h"
#include "solver/collision_cost.h"
#include "solver/optim/activation.h"
#include "solver/optim/costs.h"
#include "solver/secondary_cost.h"

#include <gtest/gtest.h>

#include <functional>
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

TaskStatistics SomeStatistics(int d, std::mt19937& rng) {
  TaskStatistics s;
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (int k = 0; k < 5; ++k) {
    s.time.push_back(k / 4.0);
    Eigen::MatrixXd A(d, d);
    for (int i = 0; i < A.size(); ++i) A.data()[i] = 0.05 * u(rng) / 0.2;
    s.covariance.push_back(A * A.transpose() + 1e-3 * Eigen::MatrixXd::Identity(d, d));
  }
  s.mean = Eigen::MatrixXd(5, d);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < d; ++j) s.mean(k, j) = u(rng);
  return s;
}

// ---------------------------------------------------------------- every registered term

// One term as a function of a flat vector x (q for state terms and null-space costs, the
// stacked Q for trajectory terms), with its analytic gradient (the one convention: added to
// *grad, null for the value only) and a sampler of points where the term is active.
struct TermCase {
  std::function<double(const Eigen::VectorXd& x, Eigen::VectorXd* grad)> f;
  std::function<bool(std::mt19937& rng, Eigen::VectorXd& x)> sample;  // false: try another
  double h = 1e-6;     // central-difference step
  double tol = 1e-6;   // max relative error
  int points = 4;      // active points to check
};

// The null-space cost names next to the optimiser's (CostTermNames()).
const std::vector<std::string>& AllTermNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = CostTermNames();
    n.push_back("imitation_polar");
    n.push_back("secondary_joint_limits");
    n.push_back("secondary_collision_proximity");
    return n;
  }();
  return names;
}

Fixture& SharedFixture() {
  static Fixture f;
  return f;
}

// q near the start, with every limited joint pushed into its limit band on alternate sides.
Eigen::VectorXd NearLimits(const Model& model, const Eigen::VectorXd& q0, double band, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.1, 0.9);
  Eigen::VectorXd q = q0;
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    if (!std::isfinite(c.lower) || !std::isfinite(c.upper)) continue;
    const double into = u(rng) * band * (c.upper - c.lower);
    q[i] = (i % 2) ? c.lower + into : c.upper - into;
  }
  return q;
}

TermCase MakeCase(const std::string& name) {
  Fixture& f = SharedFixture();
  const Model& model = f.model;
  const LinkedObjects* links = &f.links;
  const int T = 30;
  auto state_fn = [&model, links](std::shared_ptr<StateTerm> term, int t, int T_) {
    auto data = std::make_shared<Data>(model);
    return [&model, links, term, data, t, T_](const Eigen::VectorXd& q, Eigen::VectorXd* grad) {
      ForwardKinematics(model, *data, q);
      return term->Evaluate(State{model, *data, links, t, T_, 0.01}, grad);
    };
  };
  auto near_start = [&f](double spread) {
    return [&f, spread](std::mt19937& rng, Eigen::VectorXd& q) {
      q = RandomNear(f.model, f.q0, spread, rng);
      return true;
    };
  };
  std::mt19937 stats_rng(11);
  TermCase c;
  if (name == "imitation") {
    auto task = std::make_shared<PositionTask>("L1_in_L2", BodyRef::Linked(0), BodyRef::Linked(1), BodyRef::Linked(1));
    c.f = state_fn(std::make_shared<ImitationTerm>(TaskStack({task}), SomeStatistics(3, stats_rng)), 7, T);
    c.sample = near_start(0.3);
  } else if (name == "imitation_polar") {
    auto task = std::make_shared<PolarTask>("L1_axis_in_L2", BodyRef::Linked(0), BodyRef::Linked(1), Vec3::UnitZ());
    TaskStatistics s = SomeStatistics(2, stats_rng);
    s.mean.col(0).array() += 0.6;  // θ away from the pole
    s.wrap = {false, true};
    c.f = state_fn(std::make_shared<ImitationTerm>(TaskStack({task}), s), 10, 20);
    c.sample = [&f, task](std::mt19937& rng, Eigen::VectorXd& q) {
      q = RandomNear(f.model, f.q0, 0.5, rng);
      Data d(f.model);
      ForwardKinematics(f.model, d, q);
      Eigen::VectorXd x(2);
      task->Value(f.model, d, &f.links, x);
      return x[0] >= 0.1;  // φ meaningless at the pole
    };
    c.tol = 1e-5;
  } else if (name == "final_target") {
    auto task = std::make_shared<PositionTask>("L1_in_L2", BodyRef::Linked(0), BodyRef::Linked(1), BodyRef::Linked(1));
    c.f = state_fn(std::make_shared<FinalTargetTerm>(TaskStack({task}), Eigen::Vector3d(0, 0, 0.12),
                                                     Eigen::Vector3d(0.01, 0.01, 0.005)),
                   T, T);
    c.sample = near_start(0.3);
  } else if (name == "collision" || name == "secondary_collision_proximity") {
    auto cmodel = std::make_shared<CollisionModel>(f.model);
    std::vector<int> all(cmodel->num_pairs());
    for (int i = 0; i < cmodel->num_pairs(); ++i) all[i] = i;
    if (name == "collision") {
      c.f = state_fn(std::make_shared<CollisionTerm>(cmodel, all, 0.15), 3, T);
    } else {
      auto cost = std::make_shared<CollisionCost>(*cmodel, 0.15, 2.0);
      auto data = std::make_shared<Data>(model);
      c.f = [&model, cost, data](const Eigen::VectorXd& q, Eigen::VectorXd* grad) {
        ForwardKinematics(model, *data, q);
        Eigen::VectorXd g = Eigen::VectorXd::Zero(model.nq());
        const double H = cost->Evaluate(model, *data, g);
        if (grad) *grad += g;
        return H;
      };
    }
    // Penetration depths are not smooth enough for a finite-difference check; nothing within
    // the margin checks nothing. GJK's tolerance needs the larger step.
    c.sample = [&f, cmodel, fn = c.f](std::mt19937& rng, Eigen::VectorXd& q) {
      q = RandomNear(f.model, f.q0, 0.4, rng);
      Data d(f.model);
      ForwardKinematics(f.model, d, q);
      CollisionData cd(*cmodel);
      return MinimumDistance(*cmodel, d, cd) >= 0.005 && fn(q, nullptr) > 0;
    };
    c.h = 1e-5;
    c.tol = 1e-4;
  } else if (name == "joint_limits") {
    c.f = state_fn(std::make_shared<JointLimitTerm>(model, 0.2), 0, 10);
    c.sample = [&f](std::mt19937& rng, Eigen::VectorXd& q) {
      q = NearLimits(f.model, f.q0, 0.2, rng);
      return true;
    };
  } else if (name == "secondary_joint_limits") {
    auto cost = std::make_shared<JointLimitCost>(model, 0.2, 1.5);
    auto data = std::make_shared<Data>(model);
    c.f = [&model, cost, data](const Eigen::VectorXd& q, Eigen::VectorXd* grad) {
      ForwardKinematics(model, *data, q);
      Eigen::VectorXd g = Eigen::VectorXd::Zero(model.nq());
      const double H = cost->Evaluate(model, *data, g);
      if (grad) *grad += g;
      return H;
    };
    c.sample = [&f](std::mt19937& rng, Eigen::VectorXd& q) {
      q = NearLimits(f.model, f.q0, 0.2, rng);
      return true;
    };
  } else if (name == "smoothness") {
    const int nq = 6, steps = 12;
    Eigen::VectorXd w(nq);
    w << 1, 2, 0.5, 1, 0, 3;
    auto term = std::make_shared<SmoothnessTerm>(w);
    c.f = [term, nq, steps](const Eigen::VectorXd& x, Eigen::VectorXd* grad) {
      const Eigen::MatrixXd Q = Eigen::Map<const Eigen::MatrixXd>(x.data(), nq, steps + 1);
      Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nq, steps + 1);
      const double v = term->Evaluate(Q, 0.02, grad ? &G : nullptr);
      if (grad) *grad += Eigen::Map<const Eigen::VectorXd>(G.data(), G.size());
      return v;
    };
    c.sample = [nq, steps](std::mt19937& rng, Eigen::VectorXd& x) {
      std::uniform_real_distribution<double> u(-1, 1);
      x.resize(nq * (steps + 1));
      for (int i = 0; i < x.size(); ++i) x[i] = u(rng);
      return true;
    };
  } else {
    ADD_FAILURE() << "no finite-difference case for term '" << name << "'";
  }
  return c;
}

class EveryTerm : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryTerm, GradientMatchesCentralDifferences) {
  const TermCase c = MakeCase(GetParam());
  ASSERT_TRUE(c.f && c.sample);
  std::mt19937 rng(101);
  int checked = 0;
  for (int trial = 0; trial < 40 && checked < c.points; ++trial) {
    Eigen::VectorXd x;
    if (!c.sample(rng, x)) continue;
    Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
    const double v = c.f(x, &g);
    EXPECT_EQ(v, c.f(x, nullptr)) << "value with and without the gradient";
    // The convention: the gradient is added, not written.
    Eigen::VectorXd g2 = Eigen::VectorXd::Ones(x.size());
    c.f(x, &g2);
    EXPECT_LT((g2 - g - Eigen::VectorXd::Ones(x.size())).cwiseAbs().maxCoeff(), 1e-12);
    Eigen::VectorXd fd(x.size());
    for (int i = 0; i < x.size(); ++i) {
      Eigen::VectorXd xp = x, xm = x;
      xp[i] += c.h;
      xm[i] -= c.h;
      fd[i] = (c.f(xp, nullptr) - c.f(xm, nullptr)) / (2 * c.h);
    }
    const double err = (g - fd).cwiseAbs().maxCoeff() / (1e-8 + fd.cwiseAbs().maxCoeff());
    EXPECT_LT(err, c.tol) << GetParam() << " trial " << trial << " value " << v;
    EXPECT_GT(v, 0.0) << GetParam() << " inactive at trial " << trial;
    ++checked;
  }
  EXPECT_GE(checked, 3) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(All, EveryTerm, ::testing::ValuesIn(AllTermNames()),
                         [](const auto& param_info) { return param_info.param; });

// ---------------------------------------------------------------- least-squares forms

// Every term's Gauss–Newton roots (Roots, costs.h): Σ ρ² equals the term's value, the gradient
// is the one of Evaluate, and ∂ρ/∂q (asked with S = I) matches central differences of the
// root vector. State terms at one state; smoothness on one step (S_t = [I 0], S_t+1 = [0 I]).
struct RootsCase {
  // Root vector (fixed size) and, if D is non-null, its Jacobian; returns the term's value.
  std::function<double(const Eigen::VectorXd& x, Eigen::VectorXd& rho, Eigen::MatrixXd* D)> f;
  std::function<double(const Eigen::VectorXd& x)> value;  // Evaluate of the term
  std::function<bool(std::mt19937& rng, Eigen::VectorXd& x)> sample;
  double h = 1e-6, tol = 1e-6;
};

RootsCase MakeRootsCase(const std::string& name) {
  Fixture& f = SharedFixture();
  const Model& model = f.model;
  const LinkedObjects* links = &f.links;
  std::mt19937 stats_rng(11);
  auto state_case = [&model, links](std::shared_ptr<StateTerm> term, int t, int T) {
    auto data = std::make_shared<Data>(model);
    auto roots = std::make_shared<Roots>();
    RootsCase c;
    c.f = [&model, links, term, data, roots, t, T](const Eigen::VectorXd& q, Eigen::VectorXd& rho,
                                                    Eigen::MatrixXd* D) {
      ForwardKinematics(model, *data, q);
      const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(model.nq(), model.nq());
      Eigen::VectorXd g = Eigen::VectorXd::Zero(model.nq()), g_ref = g;
      const State s{model, *data, links, t, T, 0.01};
      const double v = term->EvaluateRoots(s, &g, I, *roots);
      term->Evaluate(s, &g_ref);
      EXPECT_LT((g - g_ref).cwiseAbs().maxCoeff(), 1e-12 * (1 + g_ref.cwiseAbs().maxCoeff())) << term->name();
      const int n = term->num_roots(model);
      rho.setZero(n);
      if (D) D->setZero(n, model.nq());
      for (int i = 0; i < roots->count; ++i) {
        rho[roots->index[i]] = roots->rho[i];
        if (D) D->row(roots->index[i]) = roots->D.row(i);
      }
      return v;
    };
    c.value = [&model, links, term, data, t, T](const Eigen::VectorXd& q) {
      ForwardKinematics(model, *data, q);
      return term->Evaluate(State{model, *data, links, t, T, 0.01}, nullptr);
    };
    return c;
  };
  auto near_start = [&f](double spread) {
    return [&f, spread](std::mt19937& rng, Eigen::VectorXd& q) {
      q = RandomNear(f.model, f.q0, spread, rng);
      return true;
    };
  };
  RootsCase c;
  if (name == "imitation" || name == "imitation_polar") {
    const bool polar = name == "imitation_polar";
    std::shared_ptr<const Task> task;
    TaskStatistics st = SomeStatistics(polar ? 2 : 3, stats_rng);
    if (polar) {
      task = std::make_shared<PolarTask>("L1_axis_in_L2", BodyRef::Linked(0), BodyRef::Linked(1), Vec3::UnitZ());
      st.mean.col(0).array() += 0.6;
      st.wrap = {false, true};
    } else {
      task = std::make_shared<PositionTask>("L1_in_L2", BodyRef::Linked(0), BodyRef::Linked(1), BodyRef::Linked(1));
    }
    c = state_case(std::make_shared<ImitationTerm>(TaskStack({task}), st), 7, 30);
    c.sample = [&f, task, polar](std::mt19937& rng, Eigen::VectorXd& q) {
      q = RandomNear(f.model, f.q0, 0.4, rng);
      if (!polar) return true;
      Data d(f.model);
      ForwardKinematics(f.model, d, q);
      Eigen::VectorXd x(2);
      task->Value(f.model, d, &f.links, x);
      return x[0] >= 0.1;
    };
    c.tol = polar ? 1e-5 : 1e-6;
  } else if (name == "final_target") {
    auto task = std::make_shared<PositionTask>("L1_in_L2", BodyRef::Linked(0), BodyRef::Linked(1), BodyRef::Linked(1));
    c = state_case(std::make_shared<FinalTargetTerm>(TaskStack({task}), Eigen::Vector3d(0, 0, 0.12),
                                                     Eigen::Vector3d(0.01, 0.01, 0.005)),
                   30, 30);
    c.sample = near_start(0.3);
  } else if (name == "collision") {
    auto cmodel = std::make_shared<CollisionModel>(f.model);
    std::vector<int> all(cmodel->num_pairs());
    for (int i = 0; i < cmodel->num_pairs(); ++i) all[i] = i;
    c = state_case(std::make_shared<CollisionTerm>(cmodel, all, 0.15), 3, 30);
    c.sample = [&f, cmodel, value = c.value](std::mt19937& rng, Eigen::VectorXd& q) {
      q = RandomNear(f.model, f.q0, 0.4, rng);
      Data d(f.model);
      ForwardKinematics(f.model, d, q);
      CollisionData cd(*cmodel);
      return MinimumDistance(*cmodel, d, cd) >= 0.005 && value(q) > 0;
    };
    c.h = 1e-5;
    c.tol = 1e-4;
  } else if (name == "joint_limits") {
    c = state_case(std::make_shared<JointLimitTerm>(model, 0.2), 0, 10);
    c.sample = [&f](std::mt19937& rng, Eigen::VectorXd& q) {
      q = NearLimits(f.model, f.q0, 0.2, rng);
      return true;
    };
  } else if (name == "smoothness") {
    const int nq = 6;
    Eigen::VectorXd w(nq);
    w << 1, 2, 0.5, 1, 0, 3;
    auto term = std::make_shared<SmoothnessTerm>(w);
    auto roots = std::make_shared<Roots>();
    c.f = [term, roots, nq](const Eigen::VectorXd& x, Eigen::VectorXd& rho, Eigen::MatrixXd* D) {
      Eigen::MatrixXd S0 = Eigen::MatrixXd::Zero(nq, 2 * nq), S1 = S0;
      S0.leftCols(nq).setIdentity();
      S1.rightCols(nq).setIdentity();
      term->StepRoots(x.head(nq), x.tail(nq), 0.02, S0, S1, *roots);
      rho.setZero(term->num_step_roots(nq));
      if (D) D->setZero(nq, 2 * nq);
      for (int i = 0; i < roots->count; ++i) {
        rho[roots->index[i]] = roots->rho[i];
        if (D) D->row(roots->index[i]) = roots->D.row(i);
      }
      const Eigen::MatrixXd Q = Eigen::Map<const Eigen::MatrixXd>(x.data(), nq, 2);
      return term->Evaluate(Q, 0.02, nullptr);
    };
    c.value = [term, nq](const Eigen::VectorXd& x) {
      return term->Evaluate(Eigen::Map<const Eigen::MatrixXd>(x.data(), nq, 2), 0.02, nullptr);
    };
    c.sample = [nq](std::mt19937& rng, Eigen::VectorXd& x) {
      std::uniform_real_distribution<double> u(-1, 1);
      x.resize(2 * nq);
      for (int i = 0; i < x.size(); ++i) x[i] = u(rng);
      return true;
    };
  } else {
    ADD_FAILURE() << "no least-squares case for term '" << name << "'";
  }
  return c;
}

std::vector<std::string> LeastSquaresTermNames() {
  std::vector<std::string> n = CostTermNames();
  n.push_back("imitation_polar");
  return n;
}

class EveryLeastSquaresTerm : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryLeastSquaresTerm, RootsGiveTheValueAndMatchCentralDifferences) {
  const RootsCase c = MakeRootsCase(GetParam());
  ASSERT_TRUE(c.f && c.sample);
  std::mt19937 rng(103);
  int checked = 0;
  for (int trial = 0; trial < 40 && checked < 4; ++trial) {
    Eigen::VectorXd x;
    if (!c.sample(rng, x)) continue;
    Eigen::VectorXd rho, rp, rm;
    Eigen::MatrixXd D;
    const double v = c.f(x, rho, &D);
    EXPECT_EQ(v, c.value(x));
    EXPECT_NEAR(rho.squaredNorm(), v, 1e-12 * std::max(1.0, v)) << GetParam() << " trial " << trial;
    Eigen::MatrixXd fd(rho.size(), x.size());
    for (int i = 0; i < x.size(); ++i) {
      Eigen::VectorXd xp = x, xm = x;
      xp[i] += c.h;
      xm[i] -= c.h;
      c.f(xp, rp, nullptr);
      c.f(xm, rm, nullptr);
      fd.col(i) = (rp - rm) / (2 * c.h);
    }
    const double err = (D - fd).cwiseAbs().maxCoeff() / (1e-8 + fd.cwiseAbs().maxCoeff());
    EXPECT_LT(err, c.tol) << GetParam() << " trial " << trial;
    EXPECT_GT(v, 0.0) << GetParam() << " inactive at trial " << trial;
    ++checked;
  }
  EXPECT_GE(checked, 3) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(All, EveryLeastSquaresTerm, ::testing::ValuesIn(LeastSquaresTermNames()),
                         [](const auto& param_info) { return param_info.param; });

TEST(CostTerms, FinalTargetOnlyAtTheEndAndJointLimitsZeroMidRange) {
  Fixture f;
  std::mt19937 rng(13);
  auto task = std::make_shared<PositionTask>("L1_in_L2", BodyRef::Linked(0), BodyRef::Linked(1), BodyRef::Linked(1));
  FinalTargetTerm term(TaskStack({task}), Eigen::Vector3d(0, 0, 0.12), Eigen::Vector3d(0.01, 0.01, 0.005));
  const Eigen::VectorXd q = RandomNear(f.model, f.q0, 0.3, rng);
  EXPECT_EQ(StateValue(term, f.model, f.links, q, 5, 30), 0.0);
  EXPECT_GT(StateValue(term, f.model, f.links, q, 30, 30), 0.0);
  JointLimitTerm limits(f.model, 0.2);
  EXPECT_EQ(StateValue(limits, f.model, f.links, NeutralConfiguration(f.model), 0, 10), 0.0);
}

// The barrier is written once: its derivatives against differences, its C² edge at u = 1 and
// its square root (the Gauss–Newton form).
TEST(Activations, CubicBarrier) {
  EXPECT_EQ(CubicBarrier(1.0).value, 0.0);
  EXPECT_EQ(CubicBarrier(1.5).d1, 0.0);
  EXPECT_NEAR(CubicBarrier(0.0).value, 1.0, 1e-15);
  EXPECT_NEAR(CubicBarrier(-1.0).value, 8.0, 1e-12);
  for (double u : {-0.7, 0.0, 0.3, 0.9, 0.999}) {
    const double h = 1e-6;
    EXPECT_NEAR(CubicBarrier(u).d1, (CubicBarrier(u + h).value - CubicBarrier(u - h).value) / (2 * h), 1e-7) << u;
    EXPECT_NEAR(CubicBarrier(u).d2, (CubicBarrier(u + h).d1 - CubicBarrier(u - h).d1) / (2 * h), 1e-6) << u;
    const BarrierRoot r = CubicBarrierRoot(u);
    EXPECT_NEAR(r.rho * r.rho, CubicBarrier(u).value, 1e-12) << u;
    EXPECT_NEAR(2 * r.rho * r.d1, CubicBarrier(u).d1, 1e-12) << u;
  }
  const ScalarActivation s = BarrierOfScaled(0.03, 0.06);
  EXPECT_NEAR(s.value, 0.125, 1e-15);
  EXPECT_NEAR(s.d1, -3 * 0.25 / 0.06, 1e-12);
}

// Distance residual rows against differences of each active shape-pair distance.
TEST(Residuals, DistanceRowsMatchCentralDifferences) {
  Fixture& f = SharedFixture();
  auto cmodel = std::make_shared<CollisionModel>(f.model);
  std::vector<int> all(cmodel->num_pairs());
  for (int i = 0; i < cmodel->num_pairs(); ++i) all[i] = i;
  DistanceResidual res(cmodel, all, 0.15);
  DistanceResidual probe(cmodel, all, 0.15);
  std::mt19937 rng(7);
  int rows = 0;
  Data d(f.model), dp(f.model);
  for (int trial = 0; trial < 20 && rows < 10; ++trial) {
    const Eigen::VectorXd q = RandomNear(f.model, f.q0, 0.4, rng);
    ForwardKinematics(f.model, d, q);
    res.Compute(f.model, d);
    for (int k = 0; k < res.size() && rows < 10; ++k) {
      const PairDistance& r = res.result(k);
      if (!r.exact || r.distance < 0.005 || r.distance >= 0.15) continue;
      Eigen::VectorXd row = Eigen::VectorXd::Zero(f.model.nq());
      res.AddRowTimes(f.model, d, k, 1.0, row);
      Eigen::VectorXd fd(f.model.nq());
      const double h = 1e-5;
      for (int i = 0; i < f.model.nq(); ++i) {
        Eigen::VectorXd qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        ForwardKinematics(f.model, dp, qp);
        probe.Compute(f.model, dp);
        const double a = probe.result(k).distance;
        ForwardKinematics(f.model, dp, qm);
        probe.Compute(f.model, dp);
        fd[i] = (a - probe.result(k).distance) / (2 * h);
      }
      EXPECT_LT((row - fd).cwiseAbs().maxCoeff(), 1e-4 * (1 + fd.cwiseAbs().maxCoeff())) << "row " << k;
      ++rows;
    }
  }
  EXPECT_GE(rows, 5);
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
