// The synthetic tutor: determinism, human-like speed profiles, its ground truth, the scenes.
#include "model/error.h"
#include "model/scene.h"
#include "solver/learning/segmentation.h"
#include "solver/learning/task_space.h"
#include "solver/learning/tutor.h"

#include <gtest/gtest.h>

#include <algorithm>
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
  s.X_W2.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  s.goal = Eigen::Vector3d(0.0, 0.0, 0.12);
  return s;
}

TEST(Tutor, DeterministicForASeed) {
  TutorOptions o;
  o.count = 3;
  o.seed = 17;
  const std::string a = FormatDemonstrations(Tutor(StackSetup(), o).Generate());
  const std::string b = FormatDemonstrations(Tutor(StackSetup(), o).Generate());
  o.seed = 18;
  const std::string c = FormatDemonstrations(Tutor(StackSetup(), o).Generate());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

// The draws come in one order whatever the compiler: the first samples of seed 17 are the ones
// the GCC builds have always written. Clang used to evaluate several draws of one expression in
// the other order (qx and qz of the rotation noise swapped, other starts), so the sanitizer
// build learnt another bimanual primitive and failed its experiment. Pinned from the GCC build.
TEST(Tutor, TheDrawsDoNotDependOnTheCompiler) {
  TutorOptions o;
  o.count = 1;
  o.seed = 17;
  const std::string text = FormatDemonstrations(Tutor(StackSetup(), o).Generate());
  std::size_t end = 0;
  for (int line = 0; line < 3; ++line) end = text.find('\n', end) + 1;
  EXPECT_EQ(text.substr(0, end),
            "demo,t,object,px,py,pz,qw,qx,qy,qz\n"
            "1,0,cup_blue,0.439918095,-0.0198594881,0.750016833,0.96865897,0.00187684627,-0.000809134486,0.248386034\n"
            "1,0,cup_red,0.417533952,0.221411565,0.749951558,0.996852704,-0.000611355743,-0.000119372875,0.0792735636\n");
}

TEST(Tutor, MovementsStartAndEndAtRestWithABellShapedSpeed) {
  TutorOptions o;
  o.count = 5;
  o.noise = 0.0;
  o.rotation_noise = 0.0;
  std::vector<std::vector<double>> phase;
  const DemonstrationSet set = Tutor(StackSetup(), o).Generate(&phase);
  ASSERT_EQ(set.demos.size(), 5u);
  for (std::size_t m = 0; m < set.demos.size(); ++m) {
    const Track& cup = set.demos[m].objects.at("cup_red");
    const std::vector<double> v = MotionSpeed(cup);
    const int n = cup.size();
    EXPECT_GT(n, 150);
    const double peak = *std::max_element(v.begin(), v.end());
    EXPECT_GT(peak, 0.2);
    EXPECT_LT(v.front(), 0.05 * peak);
    EXPECT_LT(v.back(), 0.05 * peak);
    // No jumps: the speed changes by less than a tenth of its peak from sample to sample.
    for (int i = 1; i < n; ++i) EXPECT_LT(std::abs(v[i] - v[i - 1]), 0.1 * peak) << m << " " << i;
    // The phase runs monotonically from 0 to 1 over the samples.
    ASSERT_EQ(static_cast<int>(phase[m].size()), n);
    EXPECT_DOUBLE_EQ(phase[m].front(), 0.0);
    EXPECT_DOUBLE_EQ(phase[m].back(), 1.0);
    for (int i = 1; i < n; ++i) EXPECT_GT(phase[m][i], phase[m][i - 1]);
    // L2 stays put (up to sensor noise, here none).
    const Track& base = set.demos[m].objects.at("cup_blue");
    EXPECT_LT((base.p.front() - base.p.back()).norm(), 1e-12);
  }
}

TEST(Tutor, EmpiricalStatisticsMatchTheGroundTruth) {
  // Many demonstrations, evaluated at their true phase: the sample mean and standard
  // deviation of the task value must match TrueMean / TrueCovariance.
  for (TutorTask task : {TutorTask::kStack, TutorTask::kRotate}) {
    TutorOptions o;
    o.task = task;
    o.count = 400;
    o.seed = 3;
    const Tutor tutor(StackSetup(), o);
    std::vector<std::vector<double>> phase;
    const DemonstrationSet set = tutor.Generate(&phase);
    const std::vector<TaskTrajectory> tr = ProjectDemonstrations(set.demos, tutor.task_space(), "tutor");
    const int d = tutor.task_space().dim();
    for (double s : {0.0, 0.2, 0.5, 0.8, 1.0}) {
      Eigen::VectorXd sum = Eigen::VectorXd::Zero(d), sq = Eigen::VectorXd::Zero(d);
      for (std::size_t m = 0; m < tr.size(); ++m) {
        // The task value at exactly phase s, interpolated between the bracketing samples.
        const std::vector<double>& ph = phase[m];
        const int i = std::clamp(static_cast<int>(std::upper_bound(ph.begin(), ph.end(), s) - ph.begin()) - 1, 0,
                                 static_cast<int>(ph.size()) - 2);
        const double a = std::clamp((s - ph[i]) / (ph[i + 1] - ph[i]), 0.0, 1.0);
        const Eigen::VectorXd x = ((1.0 - a) * tr[m].x.row(i) + a * tr[m].x.row(i + 1)).transpose();
        sum += x;
        sq += x.cwiseAbs2();
      }
      const Eigen::VectorXd mean = sum / tr.size();
      const Eigen::VectorXd sd = (sq / tr.size() - mean.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
      const Eigen::VectorXd true_mean = tutor.TrueMean(s);
      const Eigen::VectorXd true_sd = tutor.TrueCovariance(s).diagonal().cwiseSqrt();
      for (int c = 0; c < d; ++c) {
        // Near the pole the angles are not Gaussian (θ = |tilt| is folded, φ is set by noise).
        if (c >= 3 && true_mean[3] < 0.3) continue;
        const double tolerance = 4.0 * true_sd[c] / std::sqrt(tr.size()) + 1e-4;  // phase grid + noise
        EXPECT_NEAR(mean[c], true_mean[c], tolerance + 0.002 * std::abs(true_mean[c]))
            << TutorTaskName(task) << " s=" << s << " c=" << c;
        EXPECT_NEAR(sd[c], true_sd[c], 0.15 * true_sd[c] + 2e-4) << TutorTaskName(task) << " s=" << s << " c=" << c;
      }
    }
    // Small spread at grasp and placement, large in between.
    const Eigen::VectorXd start = tutor.TrueCovariance(0.0).diagonal(), mid = tutor.TrueCovariance(0.5).diagonal(),
                          end = tutor.TrueCovariance(1.0).diagonal();
    EXPECT_GT(mid.head<3>().sum(), 10.0 * start.head<3>().sum());
    EXPECT_GT(mid.head<3>().sum(), 50.0 * end.head<3>().sum());
  }
}

TEST(Tutor, SetupFromTheBundledScenes) {
  const Scene stack = LoadScene(SceneDirectory() + "/stack_left.json");
  const TutorSetup s = SetupFromScene(stack, "cup_red", "cup_blue", TutorTask::kStack);
  // The red cup's bottom lands on the blue cup's top (both 0.12 m tall, origin at the bottom).
  EXPECT_LT((s.goal - Eigen::Vector3d(0, 0, 0.12)).norm(), 1e-9);
  EXPECT_LT((s.X_W1.translation() - Eigen::Vector3d(0.42, 0.22, 0.75)).norm(), 1e-9);
  TutorOptions o;
  o.count = 2;
  o.noise = 0.0;
  o.rotation_noise = 0.0;
  const Tutor tutor(s, o);
  const DemonstrationSet set = tutor.Generate();
  const TaskTrajectory end = ProjectDemonstration(set.demos[0], tutor.task_space(), "tutor");
  EXPECT_LT((end.x.bottomRows<1>().transpose() - s.goal).norm(), 0.01);  // placement spread 2 mm

  const Scene rotate = LoadScene(SceneDirectory() + "/rotate_box.json");
  const TutorSetup r = SetupFromScene(rotate, "cylinder_green", "box_yellow", TutorTask::kRotate);
  // Beside the box (0.14 × 0.08 × 0.10) on the side facing the cylinder's start, lying down.
  EXPECT_GT(r.goal.y(), 0.04 + 0.03);
  EXPECT_NEAR(r.goal.z(), 0.03, 1e-9);
  o.task = TutorTask::kRotate;
  const Tutor rt(r, o);
  const TaskTrajectory last = ProjectDemonstration(rt.Generate().demos[1], rt.task_space(), "tutor");
  EXPECT_NEAR(last.x(last.size() - 1, 3), M_PI / 2, 1e-6);
  EXPECT_NEAR(last.x(0, 3), 0.0, 1e-6);

  try {
    SetupFromScene(stack, "cup_green", "cup_blue", TutorTask::kStack);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'cup_green'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cup_red"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SetupFromScene(stack, "cup_red", "cup_red", TutorTask::kStack), InputError);
  EXPECT_THROW(ParseTutorTask("pour", "--task"), InputError);
  TutorOptions bad;
  bad.count = 0;
  EXPECT_THROW(Tutor(s, bad), InputError);
}

}  // namespace
}  // namespace motif::learning
