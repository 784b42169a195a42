// Learning end to end: learnt statistics against the tutor's ground truth, pipeline contract,
// segmentation of continuous recordings, bad input.
#include "model/error.h"
#include "solver/learning/learn.h"
#include "solver/learning/tutor.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>

namespace motif::learning {
namespace {

TutorSetup StackSetup() {
  TutorSetup s;
  s.l1 = "cup_red";
  s.l2 = "cup_blue";
  s.X_W1.translation() = Eigen::Vector3d(0.42, 0.22, 0.75);
  s.X_W2.translation() = Eigen::Vector3d(0.44, -0.02, 0.75);
  s.goal = Eigen::Vector3d(0.0, 0.0, 0.12);
  return s;
}

TutorSetup RotateSetup() {
  TutorSetup s;
  s.l1 = "cylinder_green";
  s.l2 = "box_yellow";
  s.X_W1.translation() = Eigen::Vector3d(0.42, 0.20, 0.75);
  s.X_W2.translation() = Eigen::Vector3d(0.46, -0.04, 0.75);
  s.X_W2.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  s.goal = Eigen::Vector3d(-0.08, 0.09, 0.03);
  s.tip_direction = 0.0;
  return s;
}

double Correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::ArrayXd x = a.array() - a.mean(), y = b.array() - b.mean();
  return (x * y).sum() / std::sqrt((x * x).sum() * (y * y).sum());
}

// Learnt vs true statistics of one task component over the steps k with s_k in [from, 1].
struct Comparison {
  double max_z = 0.0;          // max_k |μ_k − μ*_k| / σ*_k
  double max_timing_z = 0.0;   // max_k |μ_k − μ*_k| / (σ*_k + |dμ*/ds| δs), δs = 0.03
  double rms = 0.0;            // RMS_k |μ_k − μ*_k|
  double mean_sigma = 0.0;     // mean_k σ*_k
  double correlation = 0.0;    // corr_k(σ_k, σ*_k)
  double ratio = 0.0;          // mean σ_k / mean σ*_k
};

Comparison Compare(const Primitive& p, const Tutor& tutor, int c, double from = 0.0) {
  Comparison r;
  const Eigen::MatrixXd sd = p.StandardDeviation();
  std::vector<double> learnt, truth;
  for (int k = 0; k < p.steps(); ++k) {
    const double s = p.time[k];
    if (s < from) continue;
    const double mu = tutor.TrueMean(s)[c];
    const double sigma = std::sqrt(tutor.TrueCovariance(s)(c, c));
    const double h = 1e-4;
    const double slope = (tutor.TrueMean(std::min(1.0, s + h))[c] - tutor.TrueMean(std::max(0.0, s - h))[c]) /
                         (std::min(1.0, s + h) - std::max(0.0, s - h));
    const double e = std::abs(p.mean(k, c) - mu);
    r.max_z = std::max(r.max_z, e / sigma);
    r.max_timing_z = std::max(r.max_timing_z, e / (sigma + std::abs(slope) * 0.03));
    r.rms += e * e;
    r.mean_sigma += sigma;
    learnt.push_back(sd(k, c));
    truth.push_back(sigma);
  }
  const int n = static_cast<int>(learnt.size());
  r.rms = std::sqrt(r.rms / n);
  r.mean_sigma /= n;
  const Eigen::VectorXd a = Eigen::Map<Eigen::VectorXd>(learnt.data(), n);
  const Eigen::VectorXd b = Eigen::Map<Eigen::VectorXd>(truth.data(), n);
  r.correlation = Correlation(a, b);
  r.ratio = a.mean() / b.mean();
  return r;
}

void Report(const char* task, const Primitive& p, int c, const Comparison& r) {
  std::printf("%s %-5s: max |mu-mu*|/sigma* %.2f (with 3%% phase slack %.2f), rms |mu-mu*| %.4f vs mean sigma* %.4f, "
              "corr(sigma, sigma*) %.3f, mean sigma / mean sigma* %.2f\n",
              task, p.task.ComponentNames()[c].c_str(), r.max_z, r.max_timing_z, r.rms, r.mean_sigma, r.correlation,
              r.ratio);
}

// Shape spread (sideways, vertical) is identifiable; spread along the direction of motion is
// not: it looks like a timing difference, which DTW removes. Those components are checked
// with a 3% phase slack and a weaker profile correlation.
TEST(LearnGroundTruth, StackStatisticsFollowTheTutor) {
  TutorOptions o;
  o.count = 20;
  o.seed = 3;
  const Tutor tutor(StackSetup(), o);
  const LearnResult r = Learn(tutor.Generate(), tutor.task_space(), LearnOptions());
  const Primitive& p = r.primitive;
  ASSERT_EQ(p.dim(), 3);
  std::printf("stack: %d demonstrations, K = %d\n", p.demos, p.gmm.components());
  for (int c : {0, 2}) {  // x: sideways to the carry direction (−y), z: vertical
    const Comparison cmp = Compare(p, tutor, c);
    Report("stack", p, c, cmp);
    EXPECT_LE(cmp.max_z, 3.0) << c;
    EXPECT_LE(cmp.rms, 0.6 * cmp.mean_sigma) << c;
    EXPECT_GE(cmp.correlation, 0.9) << c;
    EXPECT_GT(cmp.ratio, 0.6) << c;
    EXPECT_LT(cmp.ratio, 1.5) << c;
  }
  const Comparison along = Compare(p, tutor, 1);
  Report("stack", p, 1, along);
  EXPECT_LE(along.max_timing_z, 3.0);
  EXPECT_GE(along.correlation, 0.5);
}

TEST(LearnGroundTruth, RotateStatisticsFollowTheTutor) {
  TutorOptions o;
  o.task = TutorTask::kRotate;
  o.count = 20;
  o.seed = 2;
  const Tutor tutor(RotateSetup(), o);
  const DemonstrationSet set = tutor.Generate();
  // The task space is found from the data: L1's z axis turns by 90°.
  const TaskSpace space = ChooseTaskSpace(set.demos, "cylinder_green", "box_yellow", "tutor");
  ASSERT_TRUE(space.polar);
  ASSERT_EQ(space.axis, 2);
  const LearnResult r = Learn(set, space, LearnOptions());
  const Primitive& p = r.primitive;
  ASSERT_EQ(p.dim(), 5);
  std::printf("rotate: %d demonstrations, K = %d\n", p.demos, p.gmm.components());
  for (int c : {0, 1, 2, 4}) {
    // φ is compared where the axis is tipped by more than ~17° (undefined at the pole).
    const Comparison cmp = Compare(p, tutor, c, c == 4 ? 0.3 : 0.0);
    Report("rotate", p, c, cmp);
    EXPECT_LE(cmp.max_z, 4.5) << c;  // the worst step is at the ends, where σ* is sensor noise only
    EXPECT_LE(cmp.rms, 0.8 * cmp.mean_sigma) << c;
    EXPECT_GE(cmp.correlation, 0.9) << c;
    EXPECT_GT(cmp.ratio, 0.6) << c;
    EXPECT_LT(cmp.ratio, 1.5) << c;
  }
  // θ runs with the phase: its spread is mostly timing.
  const Comparison theta = Compare(p, tutor, 3);
  Report("rotate", p, 3, theta);
  EXPECT_LE(theta.max_timing_z, 3.0);
  EXPECT_GE(theta.correlation, 0.6);
}

TEST(Learn, PrimitiveContract) {
  TutorOptions o;
  o.count = 6;
  o.seed = 5;
  const Tutor tutor(StackSetup(), o);
  const DemonstrationSet set = tutor.Generate();
  LearnOptions lo;
  lo.steps = 60;
  lo.name = "stack";
  const LearnResult r = Learn(set, tutor.task_space(), lo);
  const Primitive& p = r.primitive;
  EXPECT_EQ(p.name, "stack");
  EXPECT_EQ(p.demos, 6);
  ASSERT_EQ(p.steps(), 60);
  EXPECT_DOUBLE_EQ(p.time.front(), 0.0);
  EXPECT_DOUBLE_EQ(p.time.back(), 1.0);
  double duration = 0.0;
  for (const Demonstration& d : set.demos) {
    const Track& t = d.objects.at("cup_red");
    duration += (t.t.back() - t.t.front()) / 6.0;
  }
  EXPECT_NEAR(p.duration, duration, 1e-9);
  EXPECT_EQ(p.gmm.dim(), 4);
  EXPECT_GE(p.gmm.components(), 1);
  EXPECT_LE(p.gmm.components(), lo.max_components);
  EXPECT_NEAR(p.gmm.weights.sum(), 1.0, 1e-12);
  EXPECT_FALSE(p.bic_components.empty());
  for (const Eigen::MatrixXd& S : p.covariance) {
    EXPECT_LT((S - S.transpose()).norm(), 1e-15);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S).eigenvalues().minCoeff(), 0.0);
  }
  ASSERT_EQ(r.aligned.size(), 6u);
  EXPECT_EQ(r.aligned[0].rows(), 60);
  // The primitive starts at the demonstrations' start and ends on top of L2.
  EXPECT_LT((p.mean.row(59).transpose() - Eigen::Vector3d(0, 0, 0.12)).norm(), 0.006);
  EXPECT_LT((p.mean.row(0).transpose() - Eigen::Vector3d(-0.02, 0.24, 0.0)).norm(), 0.015);

  lo.components = 4;
  const Primitive fixed = Learn(set, tutor.task_space(), lo).primitive;
  EXPECT_EQ(fixed.gmm.components(), 4);
  EXPECT_TRUE(fixed.bic_components.empty());
}

TEST(Learn, ContinuousRecordingIsSegmentedFirst) {
  TutorOptions o;
  o.count = 5;
  o.seed = 8;
  o.continuous = true;
  const Tutor tutor(StackSetup(), o);
  const LearnResult r = Learn(tutor.Generate(), tutor.task_space(), LearnOptions());
  EXPECT_TRUE(r.segmented);
  EXPECT_EQ(r.primitive.demos, 5);
  EXPECT_LT((r.primitive.mean.bottomRows<1>().transpose() - Eigen::Vector3d(0, 0, 0.12)).norm(), 0.01);
}

TEST(Learn, WorldCoordinatesWhenOnlyL1IsNamed) {
  TutorOptions o;
  o.count = 4;
  const Tutor tutor(StackSetup(), o);
  TaskSpace world;
  world.l1 = "cup_red";
  const Primitive p = Learn(tutor.Generate(), world, LearnOptions()).primitive;
  EXPECT_TRUE(p.task.l2.empty());
  // Ends on top of the blue cup, in world coordinates (placement and start spreads: a few mm).
  EXPECT_LT((p.mean.bottomRows<1>().transpose() - Eigen::Vector3d(0.44, -0.02, 0.87)).norm(), 0.01);
}

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

TEST(Learn, BadInputNamesTheProblem) {
  TutorOptions o;
  o.count = 1;
  const Tutor tutor(StackSetup(), o);
  DemonstrationSet one = tutor.Generate();
  one.source = "one.csv";
  // A single demonstration is taken as a recording; it holds one movement: not enough.
  const std::string single = ErrorOf([&] { Learn(one, tutor.task_space(), LearnOptions()); });
  EXPECT_NE(single.find("one.csv"), std::string::npos) << single;
  EXPECT_NE(single.find("1 movement"), std::string::npos) << single;
  EXPECT_NE(single.find("at least 2"), std::string::npos) << single;

  o.count = 3;
  DemonstrationSet three = Tutor(StackSetup(), o).Generate();
  three.source = "three.csv";
  TaskSpace unknown = tutor.task_space();
  unknown.l2 = "cup_green";
  const std::string name = ErrorOf([&] { Learn(three, unknown, LearnOptions()); });
  EXPECT_NE(name.find("--l2"), std::string::npos) << name;
  EXPECT_NE(name.find("'cup_green'"), std::string::npos) << name;
  LearnOptions steps;
  steps.steps = 1;
  EXPECT_NE(ErrorOf([&] { Learn(three, tutor.task_space(), steps); }).find("--steps"), std::string::npos);
  LearnOptions many;
  many.components = 100000;
  EXPECT_NE(ErrorOf([&] { Learn(three, tutor.task_space(), many); }).find("--components"), std::string::npos);
}

}  // namespace
}  // namespace motif::learning
