// Every task descriptor's Jacobian against central finite differences of its value, and its
// closed-form derivative J̇(v) along a joint velocity against central differences of the Jacobian
// along v (what the rollout adjoint used before J̇ had a closed form), in seeded random
// configurations, on Baxter and H1 (when ../shared is present), on the bundled humanoid and on
// a small robot with objects built here (relative and linked-object cases).
#include "model/body_schema.h"
#include "model/error.h"
#include "model/kinematics.h"
#include "model/kinematics_derivative.h"
#include "model/tasks.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <thread>

namespace motif {
namespace {

Eigen::VectorXd RandomConfiguration(const Model& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    double lo = c.lower, hi = c.upper;
    if (!std::isfinite(lo) || !std::isfinite(hi)) lo = -M_PI, hi = M_PI;
    if (c.type == JointType::kPrismatic) lo = std::max(lo, -0.5), hi = std::min(hi, 0.5);
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

// Returns max |J − J_fd| / (1 + max |J_fd|) and whether the configuration was usable (the value is
// smooth there: no angle wrap or singularity within the step).
struct FdResult {
  double error = 0.0;
  bool usable = true;
  double vector_error = -1.0;  // J̇ᵀw in vector form against J̇ formed times w; −1: the kind has none
};

FdResult CheckTask(const Model& model, const Task& task, const LinkedObjects* links, const Eigen::VectorXd& q,
                   const std::function<bool(const Eigen::VectorXd&)>& usable) {
  Data data(model);
  ForwardKinematics(model, data, q);
  Eigen::VectorXd x(task.dim());
  Eigen::MatrixXd J(task.dim(), model.nq());
  task.Compute(model, data, links, x, J);
  FdResult r;
  if (!usable(x)) {
    r.usable = false;
    return r;
  }
  const double h = 1e-6;
  Eigen::MatrixXd Jfd(task.dim(), model.nq());
  Eigen::VectorXd xp(task.dim()), xm(task.dim());
  for (int j = 0; j < model.nq(); ++j) {
    Eigen::VectorXd qp = q, qm = q;
    qp[j] += h;
    qm[j] -= h;
    ForwardKinematics(model, data, qp);
    task.Value(model, data, links, xp);
    ForwardKinematics(model, data, qm);
    task.Value(model, data, links, xm);
    Eigen::VectorXd d = xp - xm;
    for (int k = 0; k < d.size(); ++k)
      if (std::abs(d[k]) > M_PI) r.usable = false;  // wrapped across ±π
    Jfd.col(j) = d / (2 * h);
  }
  r.error = (J - Jfd).cwiseAbs().maxCoeff() / (1.0 + Jfd.cwiseAbs().maxCoeff());
  return r;
}

// J̇(v) in closed form against (J(q + h v̂) − J(q − h v̂)) |v| / 2h, h = 1e-6, for a random v:
// max |J̇ − J̇_fd| / (1 + max |J̇_fd|). Unusable where the value wraps or the Jacobian switches
// branch (a pole) within the step.
FdResult CheckTaskDerivative(const Model& model, const Task& task, const LinkedObjects* links,
                             const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                             const std::function<bool(const Eigen::VectorXd&)>& usable) {
  Data data(model);
  ForwardKinematics(model, data, q);
  Motion motion(model);
  ComputeMotion(model, data, v, motion);
  TaskScratch scratch;
  Eigen::VectorXd x(task.dim()), xp(task.dim()), xm(task.dim());
  Eigen::MatrixXd J(task.dim(), model.nq()), Jdot(task.dim(), model.nq());
  task.Compute(model, data, links, x, J, scratch);
  task.JacobianDerivative(model, data, motion, links, Jdot, scratch);
  FdResult r;
  if (!usable(x)) {
    r.usable = false;
    return r;
  }
  const double h = 1e-6, norm = v.norm();
  Eigen::MatrixXd Jp(task.dim(), model.nq()), Jm(task.dim(), model.nq());
  ForwardKinematics(model, data, q + (h / norm) * v);
  task.Compute(model, data, links, xp, Jp, scratch);
  ForwardKinematics(model, data, q - (h / norm) * v);
  task.Compute(model, data, links, xm, Jm, scratch);
  if (((xp - xm).array().abs() > M_PI).any()) r.usable = false;
  const Eigen::MatrixXd Jdot_fd = (Jp - Jm) * (norm / (2 * h));
  r.error = (Jdot - Jdot_fd).cwiseAbs().maxCoeff() / (1.0 + Jdot_fd.cwiseAbs().maxCoeff());
  // The vector form J̇ᵀw (where the kind has one) against the formed J̇ times w, at the state of
  // the J̇ above, added onto a non-zero vector with a factor.
  ForwardKinematics(model, data, q);
  const Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(task.dim(), -0.7, 1.3);
  const Eigen::VectorXd base = Eigen::VectorXd::LinSpaced(model.nq(), 1.0, 2.0);
  Eigen::VectorXd out = base;
  if (task.AddJacobianDerivativeTransposeTimes(model, data, motion, links, w, -0.5, out)) {
    const Eigen::VectorXd expected = base - 0.5 * Jdot.transpose() * w;
    r.vector_error = (out - expected).cwiseAbs().maxCoeff() / (1.0 + expected.cwiseAbs().maxCoeff());
  } else if (out != base) {
    r.vector_error = 1.0;  // no vector form, and yet out changed
  }
  return r;
}

bool Always(const Eigen::VectorXd&) { return true; }
bool EulerUsable(const Eigen::VectorXd& x) {
  return std::abs(x[1]) < 1.3 && std::abs(x[0]) < M_PI - 0.05 && std::abs(x[2]) < M_PI - 0.05;
}
bool PolarUsable(const Eigen::VectorXd& x) { return x[0] > 0.05 && x[0] < M_PI - 0.05 && std::abs(x[1]) < M_PI - 0.05; }
bool InclinationUsable(const Eigen::VectorXd& x) { return x[0] > 0.05 && x[0] < M_PI - 0.05; }
bool GazeUsable(const Eigen::VectorXd& x) { return std::abs(x[0]) < M_PI - 0.05 && std::abs(x[1]) < 1.5; }

struct Case {
  std::unique_ptr<Task> task;
  std::function<bool(const Eigen::VectorXd&)> usable;
};

// All descriptor kinds between bodies a, b (and c as a third frame).
std::vector<Case> AllKinds(const Model& model, BodyRef a, BodyRef b, BodyRef c) {
  std::vector<Case> cases;
  cases.push_back({std::make_unique<PositionTask>("pos_world", a, BodyRef::World(), BodyRef::World()), Always});
  cases.push_back({std::make_unique<PositionTask>("pos_rel", a, b, b), Always});
  cases.push_back({std::make_unique<PositionTask>("pos_rel_in_c_xz", a, b, c, "xz"), Always});
  cases.push_back({std::make_unique<EulerTask>("euler_world", a, BodyRef::World()), EulerUsable});
  cases.push_back({std::make_unique<EulerTask>("euler_rel", a, b), EulerUsable});
  cases.push_back({std::make_unique<PolarTask>("polar_rel", a, b, Vec3(0.3, -0.2, 1.0)), PolarUsable});
  cases.push_back({std::make_unique<InclinationTask>("incl_rel", a, b, Vec3::UnitZ(), Vec3::UnitX()), InclinationUsable});
  cases.push_back({std::make_unique<ComTask>("com_world"), Always});
  cases.push_back({std::make_unique<ComTask>("com_rel_y", b, b, "y"), Always});
  cases.push_back({std::make_unique<GazeTask>("gaze", c, a), GazeUsable});
  std::vector<int> coords;
  for (int i = 0; i < model.nq(); i += 2) coords.push_back(i);
  cases.push_back({std::make_unique<JointTask>("joints", coords, model), Always});
  return cases;
}

void CheckAll(const Model& model, const std::vector<Case>& cases, const LinkedObjects* links, unsigned seed) {
  std::mt19937 rng(seed);
  for (const Case& c : cases) {
    int used = 0;
    for (int trial = 0; trial < 60 && used < 8; ++trial) {
      const Eigen::VectorXd q = RandomConfiguration(model, rng);
      const FdResult r = CheckTask(model, *c.task, links, q, c.usable);
      if (!r.usable) continue;
      ++used;
      EXPECT_LT(r.error, 1e-6) << model.name() << " task " << c.task->name() << " (" << c.task->kind() << ") trial "
                               << trial;
    }
    EXPECT_GE(used, 4) << "too few usable configurations for " << c.task->name();
    // J̇(v) along random joint velocities (one per configuration, components in [−1, 1]).
    int used_dot = 0, vector_forms = 0;
    double worst = 0.0;
    for (int trial = 0; trial < 60 && used_dot < 8; ++trial) {
      const Eigen::VectorXd q = RandomConfiguration(model, rng);
      Eigen::VectorXd v(model.nq());
      for (int i = 0; i < v.size(); ++i) v[i] = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
      const FdResult r = CheckTaskDerivative(model, *c.task, links, q, v, c.usable);
      if (!r.usable) continue;
      ++used_dot;
      worst = std::max(worst, r.error);
      EXPECT_LT(r.error, 1e-6) << model.name() << " task " << c.task->name() << " (" << c.task->kind()
                               << ") J̇ trial " << trial;
      if (r.vector_error >= 0.0) {
        ++vector_forms;
        EXPECT_LT(r.vector_error, 1e-12) << model.name() << " task " << c.task->name() << " J̇ᵀw trial " << trial;
      }
    }
    // Position, gaze and Euler tasks have the vector form (the reverse pass of the rollout adjoint uses it).
    const std::string kind = c.task->kind();
    if (kind == "position" || kind == "gaze" || kind == "euler") EXPECT_EQ(vector_forms, used_dot) << c.task->name();
    EXPECT_GE(used_dot, 4) << "too few usable configurations for J̇ of " << c.task->name();
    std::printf("%s %-16s J̇ vs differences of J: %.1e (%d states)\n", model.name().c_str(), c.task->name().c_str(),
                worst, used_dot);
  }
}

// A small robot with a planar base, a 3-DOF arm on each side and two objects on a table.
Model TwoArmModel() {
  Model m;
  m.set_name("two_arm");
  auto add = [&](const std::string& name, const std::string& parent, JointType type, Vec3 xyz, Vec3 axis,
                 double mass = 1.0) {
    Body b;
    b.name = name;
    b.parent = m.BodyIndex(parent);
    b.joint.name = name + "_joint";
    b.joint.type = type;
    b.joint.X_PJ.translation() = xyz;
    b.joint.X_PJ.linear() = Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    b.joint.axis = axis;
    b.joint.lower = -2.0;
    b.joint.upper = 2.0;
    b.inertial.mass = mass;
    b.inertial.com = Vec3(0.05, 0.01, -0.02);
    return m.AddBody(b);
  };
  add("base_x", "world", JointType::kPrismatic, Vec3(0, 0, 0), Vec3::UnitX());
  add("base_yaw", "base_x", JointType::kRevolute, Vec3(0, 0, 0.1), Vec3::UnitZ());
  for (const std::string side : {"left", "right"}) {
    const double s = side == "left" ? 1.0 : -1.0;
    add(side + "_shoulder", "base_yaw", JointType::kRevolute, Vec3(0, s * 0.2, 1.0), Vec3::UnitY());
    add(side + "_upper", side + "_shoulder", JointType::kRevolute, Vec3(0, 0, -0.05), Vec3::UnitX());
    add(side + "_elbow", side + "_upper", JointType::kRevolute, Vec3(0.3, 0, 0), Vec3(0, 1, 1));
    add(side + "_hand", side + "_elbow", JointType::kFixed, Vec3(0.25, 0, 0), Vec3::UnitZ(), 0.3);
  }
  add("head", "base_yaw", JointType::kRevolute, Vec3(0, 0, 1.3), Vec3::UnitZ());
  add("camera", "head", JointType::kFixed, Vec3(0.05, 0, 0.05), Vec3::UnitZ(), 0.0);
  for (const std::string obj : {"cup", "box"}) {
    Body b;
    b.name = obj;
    b.parent = 0;
    b.is_object = true;
    b.joint.name = obj + "_fix";
    b.joint.X_PJ.translation() = obj == "cup" ? Vec3(0.5, 0.2, 0.8) : Vec3(0.6, -0.2, 0.8);
    b.saliency = obj == "cup" ? 0.9 : 0.6;
    b.inertial.mass = 0.2;
    m.AddBody(b);
  }
  return m;
}

TEST(TaskJacobian, TwoArmModelAllKinds) {
  Model m = TwoArmModel();
  CheckAll(m, AllKinds(m, BodyRef::Of(m.BodyIndex("left_hand")), BodyRef::Of(m.BodyIndex("right_hand")),
                       BodyRef::Of(m.BodyIndex("camera"))),
           nullptr, 1);
}

TEST(TaskJacobian, LinkedObjectsAttachedToBothHands) {
  // Fig. 6b: L1 (cup) in the left hand, L2 (box) in the right hand, every kind between them.
  Model m = TwoArmModel();
  Data d(m);
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  Attach(m, d, "cup", "left_hand");
  Attach(m, d, "box", "right_hand");
  LinkedObjects links(2, 0.1, 0.05);
  links.Update(m);
  ASSERT_EQ(links.body(0), m.BodyIndex("cup"));
  ASSERT_EQ(links.body(1), m.BodyIndex("box"));
  CheckAll(m, AllKinds(m, BodyRef::Linked(0), BodyRef::Linked(1), BodyRef::Of(m.BodyIndex("camera"))), &links, 2);
}

TEST(TaskJacobian, Humanoid) {
  const Model m = LoadUrdf(DefaultRobotPath());
  CheckAll(m, AllKinds(m, BodyRef::Of(m.BodyIndex("left_hand")), BodyRef::Of(m.BodyIndex("right_hand")),
                       BodyRef::Of(m.BodyIndex("head_camera"))),
           nullptr, 3);
}

TEST(TaskJacobian, Baxter) {
  const std::string path = std::string(MOTIF_SHARED_DIR) + "/robots/baxter/baxter.urdf";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not present";
  const Model m = LoadUrdf(path);
  CheckAll(m, AllKinds(m, BodyRef::Of(m.BodyIndex("left_gripper")), BodyRef::Of(m.BodyIndex("right_hand")),
                       BodyRef::Of(m.BodyIndex("head"))),
           nullptr, 4);
}

TEST(TaskJacobian, H1) {
  const std::string path = std::string(MOTIF_SHARED_DIR) + "/robots/unitree_h1/h1.urdf";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not present";
  const Model m = LoadUrdf(path);
  CheckAll(m, AllKinds(m, BodyRef::Of(m.BodyIndex("left_elbow_link")), BodyRef::Of(m.BodyIndex("right_elbow_link")),
                       BodyRef::Of(m.BodyIndex("torso_link"))),
           nullptr, 6);
}

TEST(TaskJacobianDerivative, WrongSizesThrow) {
  const Model m = TwoArmModel();
  Data d(m);
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  Motion motion(m);
  EXPECT_THROW(ComputeMotion(m, d, Eigen::VectorXd::Zero(m.nq() + 1), motion), InputError);
  ComputeMotion(m, d, Eigen::VectorXd::Ones(m.nq()), motion);
  PositionTask t("p", BodyRef::Of(m.BodyIndex("left_hand")), BodyRef::World(), BodyRef::World());
  TaskScratch scratch;
  Eigen::MatrixXd wrong(2, m.nq());
  EXPECT_THROW(t.JacobianDerivative(m, d, motion, nullptr, wrong, scratch), InputError);
}

TEST(TaskFeedback, EulerErrorIsUniqueAcrossWrap) {
  // Target and current differ by a small rotation but their angles straddle ±π.
  EulerTask t("e", BodyRef::Of(1), BodyRef::World());
  Eigen::VectorXd cur(3), tgt(3), e(3);
  cur << M_PI - 0.01, 0.2, 0.1;
  tgt << -M_PI + 0.01, 0.2, 0.1;
  t.Error(tgt, cur, e);
  EXPECT_NEAR(e[0], 0.02, 1e-6);
  EXPECT_NEAR(e[1], 0.0, 1e-6);
  EXPECT_NEAR(e[2], 0.0, 1e-6);
}

TEST(TaskFeedback, EulerRoundTrip) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.4, 1.4);
  for (int k = 0; k < 100; ++k) {
    const Vec3 abc(2 * u(rng), u(rng), 2 * u(rng));
    EXPECT_LT((EulerTask::FromRotation(EulerTask::ToRotation(abc)) - abc).norm(), 1e-12);
  }
}

TEST(TaskFeedback, InclinationIsAccurateNearZeroAndPi) {
  Model m = TwoArmModel();
  Data d(m);
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  const int cup = m.BodyIndex("cup");
  InclinationTask same("same", BodyRef::Of(cup), BodyRef::World());
  InclinationTask flipped("flip", BodyRef::Of(cup), BodyRef::World(), Vec3::UnitZ(), -Vec3::UnitZ());
  Eigen::VectorXd x(1);
  Eigen::MatrixXd J(1, m.nq());
  same.Compute(m, d, nullptr, x, J);
  EXPECT_NEAR(x[0], 0.0, 1e-15);
  EXPECT_TRUE(J.allFinite());
  flipped.Compute(m, d, nullptr, x, J);
  EXPECT_NEAR(x[0], M_PI, 1e-15);
  EXPECT_TRUE(J.allFinite());
  // Tiny tilt: acos would lose half the digits, atan2 keeps them.
  m.mutable_body(cup).joint.X_PJ.linear() = Eigen::AngleAxisd(1e-9, Vec3::UnitX()).toRotationMatrix();
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  same.Compute(m, d, nullptr, x, J);
  EXPECT_NEAR(x[0], 1e-9, 1e-15);
}

TEST(TaskPurity, InclinationJacobianAtTheConeTipDoesNotDependOnHistory) {
  // At γ = 0 the Jacobian's axis is a function of the state alone: the same whether the task
  // was evaluated elsewhere before or not.
  Model m = TwoArmModel();
  Data d(m);
  const int cup = m.BodyIndex("cup");
  const InclinationTask fresh("fresh", BodyRef::Of(cup), BodyRef::World());
  const InclinationTask used("used", BodyRef::Of(cup), BodyRef::World());
  Eigen::VectorXd x(1);
  Eigen::MatrixXd J_fresh(1, m.nq()), J_used(1, m.nq());
  // First a tilted cup (n well defined, along a direction other than the tip's), then upright.
  m.mutable_body(cup).joint.X_PJ.linear() = Eigen::AngleAxisd(0.4, Vec3(0.3, 1.0, 0.0).normalized()).toRotationMatrix();
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  used.Compute(m, d, nullptr, x, J_used);
  EXPECT_GT(x[0], 0.3);
  m.mutable_body(cup).joint.X_PJ.linear().setIdentity();
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  used.Compute(m, d, nullptr, x, J_used);
  fresh.Compute(m, d, nullptr, x, J_fresh);
  EXPECT_EQ(x[0], 0.0);
  EXPECT_EQ(J_used, J_fresh);
}

TEST(TaskPurity, OneTaskSharedByThreadsGivesTheSerialResults) {
  // Descriptors hold no scratch: one task object evaluated from four threads at once (each with
  // its own Data and TaskScratch) gives exactly the serial values and Jacobians.
  const Model m = TwoArmModel();
  const std::vector<Case> cases = AllKinds(m, BodyRef::Of(m.BodyIndex("left_hand")),
                                           BodyRef::Of(m.BodyIndex("right_hand")), BodyRef::Of(m.BodyIndex("camera")));
  std::mt19937 rng(77);
  std::vector<Eigen::VectorXd> qs;
  for (int k = 0; k < 50; ++k) qs.push_back(RandomConfiguration(m, rng));
  auto run = [&](std::vector<Eigen::MatrixXd>& out) {
    Data data(m);
    TaskScratch scratch;
    for (const Eigen::VectorXd& q : qs) {
      ForwardKinematics(m, data, q);
      for (const Case& c : cases) {
        Eigen::VectorXd x(c.task->dim());
        Eigen::MatrixXd J(c.task->dim(), m.nq());
        c.task->Compute(m, data, nullptr, x, J, scratch);
        Eigen::MatrixXd xJ(c.task->dim(), m.nq() + 1);
        xJ << x, J;
        out.push_back(xJ);
      }
    }
  };
  std::vector<Eigen::MatrixXd> serial;
  run(serial);
  std::vector<std::vector<Eigen::MatrixXd>> parallel(4);
  std::vector<std::thread> threads;
  for (auto& p : parallel) threads.emplace_back([&run, &p] { run(p); });
  for (auto& t : threads) t.join();
  for (const auto& p : parallel) {
    ASSERT_EQ(p.size(), serial.size());
    for (std::size_t i = 0; i < p.size(); ++i) ASSERT_EQ(p[i], serial[i]) << "evaluation " << i;
  }
}

TEST(TaskErrors, WrongSizesAndUnboundSlotsThrow) {
  Model m = TwoArmModel();
  Data d(m);
  ForwardKinematics(m, d, Eigen::VectorXd::Zero(m.nq()));
  PositionTask t("p", BodyRef::Linked(0), BodyRef::World(), BodyRef::World());
  Eigen::VectorXd x(3);
  Eigen::MatrixXd J(3, m.nq());
  EXPECT_THROW(t.Compute(m, d, nullptr, x, J), InputError);  // no table for L1
  Eigen::VectorXd x2(2);
  LinkedObjects links;
  links.Update(m);
  EXPECT_THROW(t.Compute(m, d, &links, x2, J), InputError);
  EXPECT_THROW(PositionTask("bad", BodyRef::World(), BodyRef::World(), BodyRef::World(), "xw"), InputError);
  EXPECT_THROW(ParseBodyRef(m, "no_such_body"), InputError);
  EXPECT_EQ(ParseBodyRef(m, "L2").slot, 1);
  EXPECT_EQ(ParseBodyRef(m, "cup").body, m.BodyIndex("cup"));
}

}  // namespace
}  // namespace motif
