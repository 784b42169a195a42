#pragma once
/// Versions of the third-party libraries linked into each motif library (for `motif inspect`
/// and bug reports). Each folder reports its own dependencies in its own versions.h:
/// model/ here, solver/versions.h, sim/versions.h, service/versions.h.
#include <string>
#include <utility>
#include <vector>

namespace motif {
using LibraryVersions = std::vector<std::pair<std::string, std::string>>;
LibraryVersions ModelLibraryVersions();   ///< Eigen, FCL, urdfdom (model/)
}  // namespace motif
