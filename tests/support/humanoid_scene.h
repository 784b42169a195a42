#pragma once
// The bundled humanoid with one of its shipped scenes added, at the scene's start
// configuration: the fixture of the Bullet-world tests (tests/sim).
#include "model/model.h"
#include "model/scene.h"

#include <Eigen/Core>

#include <string>

namespace motif::test {

struct HumanoidScene {
  Model model;
  Scene scene;
  Eigen::VectorXd q0;
};

inline HumanoidScene LoadHumanoidScene(const std::string& scene_name = "stack_left.json") {
  HumanoidScene h{LoadUrdf(DefaultRobotPath()), LoadScene(SceneDirectory() + "/" + scene_name), {}};
  AddScene(h.model, h.scene);
  h.q0 = SceneStartConfiguration(h.model, h.scene);
  return h;
}

}  // namespace motif::test
