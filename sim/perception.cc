#include "sim/perception.h"

#include "model/error.h"

#include <Eigen/Geometry>

#include <cmath>

namespace motif::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Half extents of a shape along its own axes (meshes: unknown, the centre only).
Vec3 HalfExtents(const Geometry& g) {
  switch (g.kind) {
    case Geometry::Kind::kBox: return 0.5 * g.size;
    case Geometry::Kind::kSphere: return Vec3::Constant(g.size.x());
    case Geometry::Kind::kCylinder: return Vec3(g.size.x(), g.size.x(), 0.5 * g.size.y());
    case Geometry::Kind::kCapsule: return Vec3(g.size.x(), g.size.x(), 0.5 * g.size.y() + g.size.x());
    case Geometry::Kind::kMesh: return Vec3::Zero();
  }
  return Vec3::Zero();
}

}  // namespace

HeadCamera::HeadCamera(const Model& model, int camera_body, CameraOptions o)
    : options_(o), camera_(camera_body), rng_(o.seed) {
  auto check = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("head camera: " + what);
  };
  check(camera_body > 0 && camera_body < model.num_bodies() && !model.body(camera_body).is_object,
        "the camera body must be a robot body, got index " + std::to_string(camera_body));
  check(o.horizontal_fov_deg > 0 && o.horizontal_fov_deg < 180, "horizontal_fov_deg must be in (0, 180)");
  check(o.vertical_fov_deg > 0 && o.vertical_fov_deg < 180, "vertical_fov_deg must be in (0, 180)");
  check(o.range > 0 && std::isfinite(o.range), "range must be a finite number > 0 (m)");
  check(o.rate > 0 && o.rate <= 1000, "rate must be in (0, 1000] Hz");
  check(o.position_sigma >= 0 && std::isfinite(o.position_sigma), "position_sigma must be a finite number >= 0 (m)");
  check(o.angle_sigma_deg >= 0 && o.angle_sigma_deg <= 90, "angle_sigma_deg must be in [0, 90]");
  check(o.min_visible_fraction > 0 && o.min_visible_fraction <= 1, "min_visible_fraction must be in (0, 1]");
  // The camera's own head: its body and the bodies rigidly above it, up to the first one
  // that a moving joint carries.
  for (int b = camera_body; b > 0; b = model.body(b).parent) {
    ignore_.push_back(b);
    if (model.body(b).joint.moving()) break;
  }
  points_.resize(model.num_bodies());
  for (int b = 0; b < model.num_bodies(); ++b) {
    if (!model.body(b).is_object) continue;
    for (const Geometry& g : model.body(b).collisions) {
      const Vec3 h = 0.7 * HalfExtents(g);
      points_[b].push_back(g.X_BG.translation());
      for (int a = 0; a < 3; ++a)
        for (double s : {-1.0, 1.0}) {
          if (h[a] == 0.0) continue;
          Vec3 p = Vec3::Zero();
          p[a] = s * h[a];
          points_[b].push_back(g.X_BG * p);
        }
    }
    if (points_[b].empty()) points_[b].push_back(Vec3::Zero());  // no shape: its frame origin
  }
}

std::vector<Visibility> HeadCamera::Look(const World& world) const {
  const Iso3 X_WC = world.BodyPose(camera_);
  const Iso3 X_CW = X_WC.inverse();
  const double tan_h = std::tan(0.5 * options_.horizontal_fov_deg * kDeg);
  const double tan_v = std::tan(0.5 * options_.vertical_fov_deg * kDeg);
  std::vector<Visibility> out;
  for (int b : world.objects()) {
    Visibility v;
    v.body = b;
    const Iso3 X_WO = world.BodyPose(b);
    for (const Vec3& p_O : points_[b]) {
      ++v.points;
      const Vec3 p_W = X_WO * p_O;
      const Vec3 p_C = X_CW * p_W;
      // Along +x; azimuth from y, elevation from z (a rectangular image).
      if (p_C.x() <= 0 || p_C.norm() > options_.range) continue;
      if (std::abs(p_C.y()) > tan_h * p_C.x() || std::abs(p_C.z()) > tan_v * p_C.x()) continue;
      ++v.in_view;
      // The ray ends just past the point, so the object's own surface is the first hit.
      const Vec3 from = X_WC.translation();
      const Vec3 dir = (p_W - from).normalized();
      const int hit = world.RayTest(from, p_W + 0.01 * dir, ignore_);
      if (hit == b || hit == World::kNoHit) ++v.visible;
      else v.occluder = hit;
    }
    v.seen = v.in_view > 0 && v.visible_fraction() >= options_.min_visible_fraction;
    out.push_back(v);
  }
  return out;
}

std::vector<Observation> HeadCamera::Observe(const World& world) {
  std::vector<Observation> out;
  const double t = world.time();
  if (t + 1e-9 < static_cast<double>(next_) / options_.rate) return out;
  next_ = static_cast<long long>(std::floor(t * options_.rate + 1e-9)) + 1;
  std::normal_distribution<double> n01(0.0, 1.0);
  for (const Visibility& v : Look(world)) {
    if (!v.seen) continue;
    Observation o;
    o.body = v.body;
    o.time = t;
    o.pose = world.BodyPose(v.body);
    const Vec3 dp(n01(rng_), n01(rng_), n01(rng_));
    const Vec3 dr(n01(rng_), n01(rng_), n01(rng_));
    o.pose.translation() += options_.position_sigma * dp;
    const Vec3 rv = options_.angle_sigma_deg * kDeg * dr;
    if (rv.norm() > 0) o.pose.linear() = Eigen::AngleAxisd(rv.norm(), rv.normalized()).toRotationMatrix() * o.pose.linear();
    out.push_back(o);
  }
  return out;
}

}  // namespace motif::sim
