// Collision distances of the bundled humanoid in its default scene (DefaultRobotPath() +
// DefaultScenePath()), with the default CollisionModel pair list.
//
// Distance/humanoid_default_scene: one evaluation = the exact distance of every configured
//   body pair (no cutoff): ComputeDistances. Within a body pair, shape pairs whose
//   bounding-sphere bound cannot beat the pair's minimum so far are not computed (counter
//   `evaluated` at the start configuration). Configurations: 16 seeded random ones in the joint
//   limits (base kept within ±0.2 m / ±0.3 rad of the start, so the arms reach table and cups),
//   cycled; forward kinematics is done in set-up. Self-penetrating ones (arms through the
//   torso) are part of the mix; counter `penetrating` = their share of shape pairs.
// Distance/humanoid_default_scene_start: the same at the scene's start configuration (no
//   penetration), and FclPublicDistance/humanoid_default_scene_start: the shape pairs ours
//   evaluates there, through FCL's public fcl::distance(CollisionObject, CollisionObject) with
//   GST_LIBCCD and the same GJK tolerance (poses set per evaluation, the result reused and
//   cleared per call; signed distance off, since nothing penetrates there), for comparison.
// ProximityCost/humanoid_default_scene: H and ∂H/∂q with margin 0.05 m (shape pairs whose
//   bounding spheres are farther apart than the margin are skipped), random configurations.
// MinimumDistance/humanoid_default_scene: the smallest distance (the running minimum is used
//   as cutoff), random configurations.
// Time per evaluation in µs; counters: pairs (body pairs), shape_pairs.
#include "model/collision.h"
#include "model/kinematics.h"
#include "model/model.h"
#include "model/scene.h"

#include <benchmark/benchmark.h>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include <memory>
#include <random>
#include <vector>

namespace motif {
namespace {

struct Humanoid {
  Model model;
  Eigen::VectorXd q0;
  std::unique_ptr<CollisionModel> cm;
  std::vector<Data> data;  // 16 random configurations, FK done
  Humanoid() {
    model = LoadUrdf(DefaultRobotPath());
    const Scene scene = LoadScene(DefaultScenePath());
    AddScene(model, scene);
    q0 = SceneStartConfiguration(model, scene);
    cm = std::make_unique<CollisionModel>(model);
    std::mt19937 rng(2024);
    for (int k = 0; k < 16; ++k) {
      Eigen::VectorXd q(model.nq());
      for (int i = 0; i < model.nq(); ++i) {
        const Coordinate& c = model.coordinate(i);
        q[i] = std::uniform_real_distribution<double>(c.lower, c.upper)(rng);
      }
      for (int i = 0; i < 3; ++i) {
        const double span = i < 2 ? 0.2 : 0.3;
        q[i] = q0[i] + std::uniform_real_distribution<double>(-span, span)(rng);
      }
      data.emplace_back(model);
      ForwardKinematics(model, data.back(), q);
    }
  }
};

const Humanoid& Get() {
  static const Humanoid h;
  return h;
}

void Counters(benchmark::State& state, const CollisionModel& cm) {
  state.counters["pairs"] = cm.num_pairs();
  state.counters["shape_pairs"] = static_cast<double>(cm.shape_pairs().size());
}

void BM_Distance(benchmark::State& state) {
  const Humanoid& h = Get();
  CollisionData cd(*h.cm);
  std::size_t k = 0;
  double penetrating = 0, total = 0;
  for (auto _ : state) {
    ComputeDistances(*h.cm, h.data[k], cd);
    benchmark::DoNotOptimize(cd.pair_results.data());
    k = (k + 1) % h.data.size();
  }
  for (const Data& d : h.data) {
    ComputeDistances(*h.cm, d, cd);
    for (const PairDistance& r : cd.shape_results) {
      penetrating += r.distance < 0;
      ++total;
    }
  }
  Counters(state, *h.cm);
  state.counters["penetrating"] = penetrating / total;
}
BENCHMARK(BM_Distance)->Name("Distance/humanoid_default_scene")->Unit(benchmark::kMicrosecond);

void BM_DistanceStart(benchmark::State& state) {
  const Humanoid& h = Get();
  CollisionData cd(*h.cm);
  Data data(h.model);
  ForwardKinematics(h.model, data, h.q0);
  for (auto _ : state) {
    ComputeDistances(*h.cm, data, cd);
    benchmark::DoNotOptimize(cd.pair_results.data());
  }
  Counters(state, *h.cm);
  ComputeDistances(*h.cm, data, cd);
  int evaluated = 0;
  for (const PairDistance& r : cd.shape_results) evaluated += r.exact;
  state.counters["evaluated"] = evaluated;
  state.counters["min_distance"] = MinimumDistance(*h.cm, data, cd);
}
BENCHMARK(BM_DistanceStart)->Name("Distance/humanoid_default_scene_start")->Unit(benchmark::kMicrosecond);

// The same shape pairs through the public FCL API.
std::shared_ptr<fcl::CollisionGeometryd> FclGeometry(const Geometry& g) {
  const Vec3& s = g.size;
  switch (g.kind) {
    case Geometry::Kind::kBox: return std::make_shared<fcl::Boxd>(s.x(), s.y(), s.z());
    case Geometry::Kind::kSphere: return std::make_shared<fcl::Sphered>(s.x());
    case Geometry::Kind::kCylinder: return std::make_shared<fcl::Cylinderd>(s.x(), s.y());
    case Geometry::Kind::kCapsule: return std::make_shared<fcl::Capsuled>(s.x(), s.y());
    case Geometry::Kind::kMesh: break;
  }
  return nullptr;
}

void BM_FclPublicDistanceStart(benchmark::State& state) {
  const Humanoid& h = Get();
  const CollisionModel& cm = *h.cm;
  Data data(h.model);
  ForwardKinematics(h.model, data, h.q0);
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
  for (const CollisionShape& s : cm.shapes())
    objects.push_back(std::make_unique<fcl::CollisionObjectd>(
        FclGeometry(h.model.body(s.body).collisions[s.geometry]), data.X_WB[s.body] * s.X_BG));
  fcl::DistanceRequestd request;
  request.gjk_solver_type = fcl::GST_LIBCCD;
  request.enable_nearest_points = true;
  request.enable_signed_distance = false;
  request.distance_tolerance = cm.options().gjk_tolerance;
  fcl::DistanceResultd result;
  // The shape pairs ours computes exactly at q0 (the others cannot be their body pair's minimum).
  CollisionData cd(cm);
  ComputeDistances(cm, data, cd);
  std::vector<int> evaluated;
  for (std::size_t k = 0; k < cm.shape_pairs().size(); ++k)
    if (cd.shape_results[k].exact) evaluated.push_back(static_cast<int>(k));
  double sum = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < objects.size(); ++i) {  // poses, as ours computes them per query
      const CollisionShape& s = cm.shapes()[i];
      objects[i]->setTransform(data.X_WB[s.body] * s.X_BG);
    }
    for (int k : evaluated) {
      const ShapePair& sp = cm.shape_pairs()[k];
      result.clear();
      sum += fcl::distance(objects[sp.shape_a].get(), objects[sp.shape_b].get(), request, result);
    }
    benchmark::DoNotOptimize(sum);
  }
  Counters(state, cm);
  state.counters["evaluated"] = static_cast<double>(evaluated.size());
}
BENCHMARK(BM_FclPublicDistanceStart)->Name("FclPublicDistance/humanoid_default_scene_start")->Unit(benchmark::kMicrosecond);

void BM_ProximityCost(benchmark::State& state) {
  const Humanoid& h = Get();
  CollisionData cd(*h.cm);
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(h.model.nq());
  std::size_t k = 0;
  for (auto _ : state) {
    grad.setZero();
    benchmark::DoNotOptimize(ProximityCost(*h.cm, h.model, h.data[k], cd, 0.05, grad));
    k = (k + 1) % h.data.size();
  }
  Counters(state, *h.cm);
}
BENCHMARK(BM_ProximityCost)->Name("ProximityCost/humanoid_default_scene")->Unit(benchmark::kMicrosecond);

void BM_MinimumDistance(benchmark::State& state) {
  const Humanoid& h = Get();
  CollisionData cd(*h.cm);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(MinimumDistance(*h.cm, h.data[k], cd));
    k = (k + 1) % h.data.size();
  }
  Counters(state, *h.cm);
}
BENCHMARK(BM_MinimumDistance)->Name("MinimumDistance/humanoid_default_scene")->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace motif
