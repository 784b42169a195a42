#include "solver/versions.h"

#include <IpoptConfig.h>
#include <nlopt.h>

namespace motif {
LibraryVersions SolverLibraryVersions() {
  int major = 0, minor = 0, bugfix = 0;
  nlopt_version(&major, &minor, &bugfix);
  return {{"Ipopt", IPOPT_VERSION},
          {"NLopt", std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(bugfix)}};
}
}  // namespace motif
