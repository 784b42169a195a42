#include "model/versions.h"

#include "model/collada.h"

#include <Eigen/Core>
#include <fcl/config.h>

namespace motif {
LibraryVersions ModelLibraryVersions() {
  return {{"Eigen", std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
                        std::to_string(EIGEN_MINOR_VERSION)},
          {"FCL", FCL_VERSION},
          {"urdfdom", "3.x (Debian 12)"},
          {"assimp", AssimpVersion()}};
}
}  // namespace motif
