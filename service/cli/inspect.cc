// motif inspect: what a robot (and its scene) looks like to motif.
#include "model/collision.h"
#include "model/error.h"
#include "model/kinematics.h"
#include "model/scene.h"
#include "model/versions.h"
#include "service/versions.h"
#include "sim/versions.h"
#include "solver/versions.h"
#include "service/cli/command.h"

#include <cmath>
#include <cstdio>
#include <map>

namespace motif::cli {
namespace {

struct InspectOptions {
  std::string urdf;
  std::string scene;
  bool no_scene = false;
  int closest = 10;
  bool versions = false;
};

std::string Limit(double v) {
  if (!std::isfinite(v)) return v < 0 ? "-inf" : "inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

int RunInspect(const InspectOptions& o) {
  const bool default_robot = o.urdf.empty();
  const std::string urdf = default_robot ? DefaultRobotPath() : o.urdf;
  // The bundled scene goes with the bundled robot; another robot gets a scene only if asked.
  const std::string scene_path = o.no_scene ? "" : (!o.scene.empty() ? o.scene : (default_robot ? DefaultScenePath() : ""));
  Model model = LoadUrdf(urdf);
  Scene scene;
  if (!scene_path.empty()) {
    scene = LoadScene(scene_path);
    AddScene(model, scene);
  }
  Eigen::VectorXd q = scene_path.empty() ? Eigen::VectorXd::Zero(model.nq()) : SceneStartConfiguration(model, scene);
  ClampToLimits(model, q);

  std::printf("robot     %s  (%s)\n", model.name().c_str(), urdf.c_str());
  if (!scene_path.empty()) std::printf("scene     %s  (%s)\n", scene.name.c_str(), scene_path.c_str());
  int robot_bodies = 0, objects = 0, shapes = 0;
  for (const Body& b : model.bodies()) {
    (b.is_object ? objects : robot_bodies) += 1;
    shapes += static_cast<int>(b.collisions.size());
  }
  std::printf("bodies    %d robot, %d scene objects, %d collision shapes\n", robot_bodies, objects, shapes);
  std::printf("DOF       %d coordinates\n", model.nq());
  std::printf("mass      %.3f kg (robot)\n", model.RobotMass());

  std::printf("\njoints (coordinate order = URDF document order)\n");
  std::printf("  %-3s %-26s %-10s %10s %10s %9s %9s\n", "#", "name", "type", "lower", "upper", "vel", "effort");
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    const Joint& j = model.body(c.body).joint;
    std::printf("  %-3d %-26s %-10s %10s %10s %9.3f %9.1f\n", i, c.name.c_str(), JointTypeName(c.type),
                Limit(c.lower).c_str(), Limit(c.upper).c_str(), c.velocity, j.effort);
  }
  for (const Body& b : model.bodies())
    if (!b.joint.mimic_of.empty())
      std::printf("  mimic %-24s = %.3g * %s + %.3g\n", b.joint.name.c_str(), b.joint.multiplier,
                  b.joint.mimic_of.c_str(), b.joint.offset);

  if (objects > 0) {
    std::printf("\nscene objects\n");
    Data data(model);
    ForwardKinematics(model, data, q);
    for (int i = 0; i < model.num_bodies(); ++i) {
      const Body& b = model.body(i);
      if (!b.is_object) continue;
      const Vec3 p = data.X_WB[i].translation();
      std::printf("  %-16s parent %-12s saliency %.2f  at (% .3f % .3f % .3f)%s\n", b.name.c_str(),
                  model.body(b.parent).name.c_str(), b.saliency, p.x(), p.y(), p.z(), b.X_BGrasp ? "  grasp frame" : "");
    }
  }

  const CollisionModel cmodel(model);
  CollisionData cdata(cmodel);
  std::map<std::string, int> by_kind;
  for (const CollisionPair& p : cmodel.pairs()) by_kind[PairKindName(p.kind)] += 1;
  std::printf("\ncollision pairs  %d  (", cmodel.num_pairs());
  bool first = true;
  for (const auto& [kind, n] : by_kind) {
    std::printf("%s%s %d", first ? "" : ", ", kind.c_str(), n);
    first = false;
  }
  std::printf(")\n");
  for (const CollisionShape& s : cmodel.shapes())
    if (s.kind == Geometry::Kind::kMesh)
      std::printf("  mesh shape: body '%s': %s (hull radius %.3f m)\n", model.body(s.body).name.c_str(),
                  model.body(s.body).collisions[s.geometry].mesh.c_str(), s.bounding_radius);
  for (const std::string& s : cmodel.skipped_shapes()) std::printf("  skipped shape: %s\n", s.c_str());
  if (cmodel.num_pairs() > 0 && o.closest > 0) {
    Data data(model);
    ForwardKinematics(model, data, q);
    std::printf("closest pairs at the start pose\n");
    for (const ClosestPair& c : ClosestPairs(cmodel, model, data, cdata, o.closest))
      std::printf("  %8.4f m  %-22s %-22s %s\n", c.result.distance, c.body_a.c_str(), c.body_b.c_str(),
                  PairKindName(c.kind));
  }
  if (o.versions) {
    std::printf("\nlibraries\n");
    for (const auto& list : {ModelLibraryVersions(), SolverLibraryVersions(), SimLibraryVersions(), ServiceLibraryVersions()})
      for (const auto& [name, version] : list) std::printf("  %-12s %s\n", name.c_str(), version.c_str());
  }
  return 0;
}

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<InspectOptions>();
  app.add_option("urdf", o->urdf, "URDF file (default: the bundled humanoid with its default scene)");
  app.add_option("--scene", o->scene, "scene JSON file to place around the robot");
  app.add_flag("--no-scene", o->no_scene, "inspect the robot alone");
  app.add_option("--closest", o->closest, "how many closest collision pairs to list (default 10)")
      ->check(CLI::Range(0, 1000000));
  app.add_flag("--versions", o->versions, "also list the versions of the linked libraries");
  return [o] { return RunInspect(*o); };
}

MOTIF_COMMAND("inspect", "bodies, joints with limits, DOF, mass, collision pairs and the closest pairs of a robot", Setup);

}  // namespace
}  // namespace motif::cli
