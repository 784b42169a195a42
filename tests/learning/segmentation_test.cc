// Segmentation of continuous recordings by object speed (hysteresis, minimum duration, gaps).
#include "solver/learning/segmentation.h"
#include "solver/learning/tutor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace motif::learning {
namespace {

double Mj(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10 - 15 * u + 6 * u * u);
}

struct Movement {
  double start, duration;
  Eigen::Vector3d to;
};

// Object "cup" rests, moves along each movement (minimum jerk), rests again; a static "box".
Demonstration Recording(const std::vector<Movement>& moves, double end, double noise, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  Demonstration rec;
  Eigen::Vector3d from(0.4, 0.2, 0.75);
  std::vector<Eigen::Vector3d> starts;
  for (const Movement& m : moves) {
    starts.push_back(from);
    from = m.to;
  }
  for (double t = 0.0; t <= end + 1e-9; t += 0.01) {
    Eigen::Vector3d p = starts.empty() ? from : starts.front();
    for (std::size_t k = 0; k < moves.size(); ++k)
      if (t >= moves[k].start) p = starts[k] + (moves[k].to - starts[k]) * Mj((t - moves[k].start) / moves[k].duration);
    rec.objects["cup"].Add(t, p + Eigen::Vector3d(n(rng), n(rng), n(rng)), Eigen::Quaterniond::Identity());
    rec.objects["box"].Add(t, Eigen::Vector3d(0.45, 0, 0.75) + Eigen::Vector3d(n(rng), n(rng), n(rng)),
                           Eigen::Quaterniond::Identity());
  }
  return rec;
}

TEST(Segmentation, SpeedOfAConstantVelocityTrackIsItsVelocity) {
  Track tr;
  for (int i = 0; i <= 100; ++i) tr.Add(0.01 * i, Eigen::Vector3d(0.2 * 0.01 * i, 0, 0), Eigen::Quaterniond::Identity());
  const std::vector<double> s = MotionSpeed(tr);
  for (double v : s) EXPECT_NEAR(v, 0.2, 1e-9);
}

TEST(Segmentation, RecordingOfFourMovementsGivesFourDemonstrations) {
  const std::vector<Movement> moves = {{1.0, 2.0, {0.45, 0.0, 0.87}},
                                       {4.5, 1.5, {0.30, 0.1, 0.75}},
                                       {7.0, 2.5, {0.50, 0.25, 0.80}},
                                       {10.5, 1.8, {0.40, 0.2, 0.75}}};
  const Demonstration rec = Recording(moves, 13.5, 0.001, 5);
  const auto intervals = FindMovements(rec, {"cup", "box"});
  ASSERT_EQ(intervals.size(), moves.size());
  for (std::size_t k = 0; k < moves.size(); ++k) {
    // Onset and offset are found where the bell-shaped speed crosses 0.02 m/s: within 0.25 s.
    EXPECT_NEAR(intervals[k].first, moves[k].start, 0.25) << k;
    EXPECT_NEAR(intervals[k].second, moves[k].start + moves[k].duration, 0.25) << k;
    EXPECT_GE(intervals[k].first, moves[k].start - 0.05 - 1e-9) << k;  // 4.45 vs 4.45 under clang -O1
  }
  const std::vector<Demonstration> demos = SegmentRecording(rec, {"cup"});
  ASSERT_EQ(demos.size(), moves.size());
  for (std::size_t k = 0; k < demos.size(); ++k) {
    EXPECT_EQ(demos[k].label, std::to_string(k + 1));
    EXPECT_EQ(demos[k].objects.size(), 2u);
    EXPECT_GT(demos[k].objects.at("cup").size(), 100);
    EXPECT_EQ(demos[k].objects.at("cup").size(), demos[k].objects.at("box").size());
  }
}

TEST(Segmentation, HysteresisKeepsASlowDipInOneMovement) {
  // Two movements 0.05 s apart with the speed dipping to ~0.03 m/s between them: above the
  // offset threshold, so one movement; with the dip below it, two.
  Track tr;
  double x = 0.0;
  for (double t = 0.0; t <= 6.0 + 1e-9; t += 0.01) {
    double v = 0.0;
    if (t > 1.0 && t < 5.0) v = (t > 2.9 && t < 3.1) ? 0.03 : 0.15;
    x += v * 0.01;
    tr.Add(t, Eigen::Vector3d(x, 0, 0), Eigen::Quaterniond::Identity());
  }
  Demonstration rec;
  rec.objects["cup"] = tr;
  EXPECT_EQ(FindMovements(rec, {}).size(), 1u);
  SegmentationOptions strict;
  strict.offset_speed = 0.04;
  EXPECT_EQ(FindMovements(rec, {}, strict).size(), 2u);
}

TEST(Segmentation, ShortBumpsAreDroppedAndRotationsCount) {
  Track tr;
  for (double t = 0.0; t <= 6.0 + 1e-9; t += 0.01) {
    Eigen::Vector3d p(0.4, 0.2, 0.75);
    if (t > 1.0 && t < 1.1) p.x() += 0.2 * (t - 1.0);  // a 0.1 s knock at 0.2 m/s
    if (t >= 1.1) p.x() += 0.02;
    // 2–4 s: turned on the spot by 90°, no translation.
    const double angle = M_PI / 2 * Mj((t - 2.0) / 2.0);
    tr.Add(t, p, Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ())));
  }
  Demonstration rec;
  rec.objects["cup"] = tr;
  const auto m = FindMovements(rec, {});
  ASSERT_EQ(m.size(), 1u);
  EXPECT_NEAR(m[0].first, 2.0, 0.45);
  EXPECT_NEAR(m[0].second, 4.0, 0.45);
  SegmentationOptions no_rotation;
  no_rotation.rho = 0.0;
  EXPECT_TRUE(FindMovements(rec, {}, no_rotation).empty());
}

TEST(Segmentation, AGapInTheSamplesEndsAMovement) {
  Track tr;
  for (double t = 0.0; t <= 4.0 + 1e-9; t += 0.01) {
    if (t > 2.0 && t < 2.6) continue;  // not observed
    tr.Add(t, Eigen::Vector3d(0.1 * t, 0, 0), Eigen::Quaterniond::Identity());
  }
  Demonstration rec;
  rec.objects["cup"] = tr;
  const auto m = FindMovements(rec, {});
  ASSERT_EQ(m.size(), 2u);
  EXPECT_NEAR(m[0].second, 2.0, 0.02);
  EXPECT_NEAR(m[1].first, 2.6, 0.02);
}

TEST(Segmentation, TutorContinuousRecordingSplitsIntoItsMovements) {
  TutorSetup setup;
  setup.l1 = "cup_red";
  setup.l2 = "cup_blue";
  setup.X_W1.translation() = Eigen::Vector3d(0.42, 0.22, 0.75);
  setup.X_W2.translation() = Eigen::Vector3d(0.44, -0.02, 0.75);
  setup.goal = Eigen::Vector3d(0, 0, 0.12);
  TutorOptions o;
  o.count = 6;
  o.seed = 4;
  o.continuous = true;
  std::vector<std::vector<double>> phase;
  const DemonstrationSet set = Tutor(setup, o).Generate(&phase);
  ASSERT_FALSE(set.has_demo_column);
  ASSERT_EQ(set.demos.size(), 1u);
  const std::vector<Demonstration> demos = SegmentRecording(set.demos[0], {"cup_red", "cup_blue"});
  ASSERT_EQ(demos.size(), 6u);
  for (std::size_t k = 0; k < demos.size(); ++k) {
    const double true_duration = 0.01 * (phase[k].size() - 1);
    const Track& cup = demos[k].objects.at("cup_red");
    EXPECT_NEAR(cup.t.back() - cup.t.front(), true_duration, 0.4) << k;
    EXPECT_LT(cup.t.back() - cup.t.front(), true_duration + 0.05) << k;
  }
}

}  // namespace
}  // namespace motif::learning
