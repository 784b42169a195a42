// Perception from the head camera in the Bullet world (sim/perception.h) and the persistent
// object memory fed by it (model/object_memory.h): what is in view is seen, an object placed
// between head and target occludes it (named), the noise is seeded with the documented
// spread, observations come at the documented rate; the memory's confidence rises with
// observations, decays while the object is occluded without losing it, the estimate beats a
// single observation, frozen locations ignore observations, a shaken object becomes L1 by
// the attention rules, and bad input is named.
#include "sim/perception.h"

#include "model/error.h"
#include "model/kinematics.h"
#include "model/linked_objects.h"
#include "model/object_memory.h"
#include "model/scene.h"
#include "sim/world.h"
#include "tests/support/humanoid_scene.h"

#include <gtest/gtest.h>

#include <cmath>

namespace motif::sim {
namespace {


const Visibility& Find(const std::vector<Visibility>& v, int body) {
  for (const Visibility& x : v)
    if (x.body == body) return x;
  throw std::runtime_error("no visibility for body " + std::to_string(body));
}

// Puts `occluder` on the line from the camera to `target`, at 60 % of the way.
void Occlude(World& world, const HeadCamera& cam, int target, int occluder) {
  const Vec3 c = world.BodyPose(cam.camera_body()).translation();
  const Vec3 t = world.BodyPose(target).translation() + Vec3(0, 0, 0.04);  // the cup's middle
  Iso3 X = world.BodyPose(occluder);
  X.translation() = c + 0.6 * (t - c) - Vec3(0, 0, 0.04);
  world.MoveObject(occluder, X);
}

TEST(HeadCamera, SeesTheCupsOnTheTableAndNotWhatIsBehindIt) {
  test::HumanoidScene s = test::LoadHumanoidScene();
  World world(s.model, s.scene, s.q0);
  HeadCamera cam(s.model, s.model.FindBody("head_camera"));
  const int red = s.model.FindBody("cup_red"), blue = s.model.FindBody("cup_blue");
  const auto v = cam.Look(world);
  EXPECT_TRUE(Find(v, red).seen) << Find(v, red).visible << "/" << Find(v, red).in_view;
  EXPECT_TRUE(Find(v, blue).seen) << Find(v, blue).visible << "/" << Find(v, blue).in_view;
  EXPECT_EQ(Find(v, blue).visible, Find(v, blue).in_view);
  // Head turned fully to one side: the cups leave the field of view.
  Eigen::VectorXd q = s.q0;
  q[s.model.CoordinateIndex("head_pan")] = s.model.coordinate(s.model.CoordinateIndex("head_pan")).upper;
  q[s.model.CoordinateIndex("head_tilt")] = s.model.coordinate(s.model.CoordinateIndex("head_tilt")).lower;
  World turned(s.model, s.scene, q);
  const auto w = cam.Look(turned);
  EXPECT_FALSE(Find(w, blue).seen);
  EXPECT_LT(Find(w, blue).in_view, Find(w, blue).points);
}

TEST(HeadCamera, AnObjectBetweenHeadAndTargetOccludesItAndIsNamed) {
  test::HumanoidScene s = test::LoadHumanoidScene();
  World world(s.model, s.scene, s.q0);
  HeadCamera cam(s.model, s.model.FindBody("head_camera"));
  const int red = s.model.FindBody("cup_red"), blue = s.model.FindBody("cup_blue");
  Occlude(world, cam, blue, red);
  const std::vector<Visibility> seen = cam.Look(world);  // kept: Find returns a reference into it
  const Visibility& v = Find(seen, blue);
  EXPECT_GT(v.in_view, 0);
  EXPECT_FALSE(v.seen) << v.visible << "/" << v.in_view;
  EXPECT_EQ(v.occluder, red);
  EXPECT_TRUE(Find(cam.Look(world), red).seen);
}

TEST(HeadCamera, NoiseIsSeededWithTheDocumentedSpreadAtTheDocumentedRate) {
  test::HumanoidScene s = test::LoadHumanoidScene();
  World world(s.model, s.scene, s.q0);
  const int blue = s.model.FindBody("cup_blue");
  CameraOptions o;
  o.rate = 100;  // one observation every 10 physics steps
  HeadCamera cam(s.model, s.model.FindBody("head_camera"), o), twin(s.model, s.model.FindBody("head_camera"), o);
  const Vec3 truth = world.BodyPose(blue).translation();
  Vec3 sum = Vec3::Zero(), sq = Vec3::Zero();
  int n = 0, instants = 0;
  for (int step = 0; step < 3000; ++step) {
    const auto obs = cam.Observe(world);
    const auto same = twin.Observe(world);
    ASSERT_EQ(obs.size(), same.size());
    if (!obs.empty()) ++instants;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      EXPECT_TRUE(obs[i].pose.isApprox(same[i].pose, 0.0)) << "the same seed gives the same noise";
      if (obs[i].body != blue) continue;
      const Vec3 e = obs[i].pose.translation() - truth;
      sum += e;
      sq += e.cwiseProduct(e);
      ++n;
    }
    world.Step();
  }
  EXPECT_EQ(instants, 300);  // 3 s at 100 Hz
  ASSERT_EQ(n, 300);
  const Vec3 mean = sum / n;
  const Vec3 sd = (sq / n - mean.cwiseProduct(mean)).cwiseSqrt();
  for (int a = 0; a < 3; ++a) {
    EXPECT_LT(std::abs(mean[a]), 3 * o.position_sigma / std::sqrt(n)) << a;
    EXPECT_GT(sd[a], 0.5 * o.position_sigma) << a;
    EXPECT_LT(sd[a], 1.6 * o.position_sigma) << a;
  }
  CameraOptions other = o;
  other.seed = 2;
  HeadCamera third(s.model, s.model.FindBody("head_camera"), other);
  World again(s.model, s.scene, s.q0);
  const auto a = HeadCamera(s.model, s.model.FindBody("head_camera"), o).Observe(again);
  const auto b = third.Observe(again);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_FALSE(a[0].pose.isApprox(b[0].pose, 1e-12)) << "another seed gives other noise";
}

TEST(ObjectMemory, OccludedTargetLosesConfidenceNotItsPlaceAndRecoversWhenSeenAgain) {
  test::HumanoidScene s = test::LoadHumanoidScene();
  World world(s.model, s.scene, s.q0);
  HeadCamera cam(s.model, s.model.FindBody("head_camera"));
  ObjectMemory memory(s.model);
  const int red = s.model.FindBody("cup_red"), blue = s.model.FindBody("cup_blue");
  const Vec3 truth = world.BodyPose(blue).translation();
  bool occluded = false;  // the occluder is held in the air (re-placed every step)
  auto run = [&](double seconds) {
    const long long steps = std::llround(seconds / world.options().time_step);
    for (long long k = 0; k < steps; ++k) {
      if (occluded) Occlude(world, cam, blue, red);
      for (const Observation& o : cam.Observe(world)) memory.Observe(o.body, o.time, o.pose);
      memory.Advance(world.time());
      world.Step();
    }
  };
  EXPECT_TRUE(memory.lost(blue)) << "nothing seen yet";
  EXPECT_EQ(memory.saliency(blue), 0.0) << "an object never seen cannot be bound";
  run(1.0);
  const double c_seen = memory.entry(blue).confidence;
  // Decaying between observations (15 Hz), observed: about 0.93.
  EXPECT_GT(c_seen, 0.9);
  EXPECT_FALSE(memory.lost(blue));
  // 15 observations filtered: closer than the camera's per-observation spread (3 mm per axis).
  EXPECT_LT((memory.entry(blue).pose.translation() - truth).norm(), 0.003);
  EXPECT_EQ(memory.entry(blue).history.size(), 15u);

  const Iso3 red_home = world.BodyPose(red);
  occluded = true;
  run(3.0);
  const double c_hidden = memory.entry(blue).confidence;
  EXPECT_LT(c_hidden, 0.5 * c_seen);
  EXPECT_FALSE(memory.lost(blue)) << "occluded for 3 s is not lost";
  EXPECT_LT((memory.entry(blue).pose.translation() - truth).norm(), 0.003) << "the place is kept";
  EXPECT_GT(memory.saliency(blue), 0.0);

  occluded = false;
  world.MoveObject(red, red_home);
  run(0.5);
  EXPECT_GT(memory.entry(blue).confidence, 0.9);
}

TEST(ObjectMemory, FrozenLocationsIgnoreObservationsAndAMovedObjectRestartsTheFilter) {
  test::HumanoidScene s = test::LoadHumanoidScene();
  ObjectMemory memory(s.model);
  const int blue = s.model.FindBody("cup_blue");
  Iso3 X = Iso3::Identity();
  X.translation() = Vec3(0.4, 0.1, 0.75);
  memory.Observe(blue, 0.0, X);
  memory.Freeze(true);
  Iso3 Y = X;
  Y.translation().x() += 0.01;
  memory.Observe(blue, 0.1, Y);
  memory.Advance(5.0);
  EXPECT_TRUE(memory.entry(blue).pose.isApprox(X));
  EXPECT_NEAR(memory.entry(blue).confidence, 0.3, 1e-12) << "no decay while frozen";
  memory.Freeze(false);
  Iso3 Z = X;
  Z.translation().y() += 0.2;  // moved by someone: beyond jump_reset
  memory.Observe(blue, 5.1, Z);
  EXPECT_TRUE(memory.entry(blue).pose.isApprox(Z));
  EXPECT_EQ(memory.entry(blue).observations, 1);
  // WriteTo puts the model's object where the memory says.
  Data data(s.model);
  ForwardKinematics(s.model, data, s.q0);
  memory.WriteTo(s.model, data);
  ForwardKinematics(s.model, data, s.q0);
  EXPECT_LT((data.X_WB[blue].translation() - Z.translation()).norm(), 1e-12);
}

TEST(ObjectMemory, AShakenObjectBecomesL1) {
  test::HumanoidScene s = test::LoadHumanoidScene();
  ObjectMemory memory(s.model);
  const int red = s.model.FindBody("cup_red"), blue = s.model.FindBody("cup_blue"),
            ball = s.model.FindBody("ball_green");
  Data data(s.model);
  ForwardKinematics(s.model, data, s.q0);
  for (int b : {red, blue, ball}) memory.Observe(b, 0.0, data.X_WB[b]);
  LinkedObjects links;
  links.Update(s.model, memory.Saliency(s.model.num_bodies()));
  EXPECT_EQ(links.body(0), red);
  EXPECT_EQ(links.body(1), blue);
  memory.Excite(ball, 1.0, 0.1);  // the tutor shakes the ball
  memory.Advance(0.2);
  links.Update(s.model, memory.Saliency(s.model.num_bodies()));
  EXPECT_EQ(links.body(0), ball);
  EXPECT_EQ(links.body(1), red);
  // The excitement fades (0.2 /s): after 20 s the scene's order is back.
  memory.Advance(20.0);
  links.Update(s.model, memory.Saliency(s.model.num_bodies()));
  EXPECT_EQ(links.body(0), red);
}

TEST(Perception, BadInputIsNamed) {
  test::HumanoidScene s = test::LoadHumanoidScene();
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const int cam = s.model.FindBody("head_camera"), blue = s.model.FindBody("cup_blue");
  EXPECT_NE(message([&] { HeadCamera(s.model, blue); }).find("robot body"), std::string::npos);
  CameraOptions o;
  o.horizontal_fov_deg = 200;
  EXPECT_NE(message([&] { HeadCamera(s.model, cam, o); }).find("horizontal_fov_deg"), std::string::npos);
  o = {};
  o.rate = NAN;
  EXPECT_NE(message([&] { HeadCamera(s.model, cam, o); }).find("rate"), std::string::npos);
  ObjectMemory memory(s.model);
  EXPECT_NE(message([&] { memory.Observe(cam, 0.0, Iso3::Identity()); }).find("not a scene object"), std::string::npos);
  Iso3 bad = Iso3::Identity();
  bad.translation().x() = NAN;
  EXPECT_NE(message([&] { memory.Observe(blue, 0.0, bad); }).find("cup_blue"), std::string::npos);
  memory.Advance(1.0);
  EXPECT_NE(message([&] { memory.Observe(blue, 0.5, Iso3::Identity()); }).find("not before"), std::string::npos);
  EXPECT_NE(message([&] { memory.Excite(blue, -1, 2.0); }).find("amount"), std::string::npos);
  ObjectMemoryOptions mo;
  mo.confidence_gain = 0;
  EXPECT_NE(message([&] { ObjectMemory(s.model, mo); }).find("confidence_gain"), std::string::npos);
  World world(s.model, s.scene, s.q0);
  EXPECT_NE(message([&] { world.RayTest(Vec3(NAN, 0, 0), Vec3::Zero()); }).find("finite"), std::string::npos);
}

}  // namespace
}  // namespace motif::sim
