#pragma once
/// Simulated perception from the head camera: which scene objects the camera sees in the
/// Bullet world, and their observed poses with seeded noise (the input of the object memory,
/// model/object_memory.h).
///
/// The camera sits at the origin of the camera body's frame and looks along its +x axis (the
/// bundled humanoid's `head_camera`; a robot description names its camera body). An object is
/// observed at an observation instant when
///  1. it lies in the field of view: some of its sample points (the centre of each collision
///     shape and ±0.7 of its half extent along the shape's three axes: 7 per shape) have an
///     azimuth within ±horizontal_fov/2 and an elevation within ±vertical_fov/2 of the camera's
///     axis, closer than `range`;
///  2. it is not occluded: of the sample points in view, at least min_visible_fraction are
///     reached by a Bullet ray test (World::RayTest) from the camera whose first hit is the
///     object itself (robot links, other objects, the table all occlude; the camera's own
///     head — the camera body and its ancestors up to the first moving joint — does not).
/// The observed pose is the true pose (World::BodyPose) with noise: a Gaussian position error of
/// position_sigma per axis and a rotation by a Gaussian rotation vector of angle_sigma per
/// axis, from a std::mt19937 seeded with `seed` (the same run observes the same noise).
/// Observations happen at t = k / rate (k = 0, 1, …): Observe() returns nothing between them.
///
/// Defaults: a 70° × 55° field of view, 3 m range, 15 Hz, 3 mm and 1° noise, half the points
/// visible.
#include "model/model.h"
#include "sim/world.h"

#include <random>
#include <vector>

namespace motif::sim {

struct CameraOptions {
  double horizontal_fov_deg = 70.0;
  double vertical_fov_deg = 55.0;
  double range = 3.0;                  ///< m
  double rate = 15.0;                  ///< Hz
  double position_sigma = 0.003;       ///< m, per axis
  double angle_sigma_deg = 1.0;        ///< per axis
  double min_visible_fraction = 0.5;   ///< of the sample points in view
  unsigned seed = 1;
};

/// What the camera sees of one object now.
struct Visibility {
  int body = -1;
  int points = 0;          ///< sample points
  int in_view = 0;         ///< of them, inside the field of view and range
  int visible = 0;         ///< of those, reached by an unobstructed ray
  int occluder = World::kNoHit;  ///< first body hit instead of the object on a blocked ray
  bool seen = false;       ///< in view and visible_fraction ≥ min_visible_fraction
  double visible_fraction() const { return in_view ? double(visible) / in_view : 0.0; }
};

struct Observation {
  int body = -1;
  double time = 0.0;
  Iso3 pose = Iso3::Identity();   ///< observed (noisy) pose in the world
};

class HeadCamera {
 public:
  /// `camera_body`: a robot body of `model`. Throws InputError for a bad body or option (named).
  HeadCamera(const Model& model, int camera_body, CameraOptions options = {});

  const CameraOptions& options() const { return options_; }
  int camera_body() const { return camera_; }
  /// Bodies the ray tests skip (the camera's own head).
  const std::vector<int>& ignored() const { return ignore_; }

  /// Visibility of every object of `world` now (no noise, no schedule).
  std::vector<Visibility> Look(const World& world) const;
  /// The observations due at world.time(): one per seen object, or none between instants.
  std::vector<Observation> Observe(const World& world);

 private:
  CameraOptions options_;
  int camera_;
  std::vector<int> ignore_;
  std::vector<std::vector<Vec3>> points_;  // object body → sample points in its frame
  std::mt19937 rng_;
  long long next_ = 0;  // index of the next observation instant
};

}  // namespace motif::sim
