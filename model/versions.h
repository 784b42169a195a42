#pragma once
/// Versions of the third-party libraries linked into each motif library (for `motif inspect`
/// and bug reports). Each folder reports its own dependencies.
#include <string>
#include <utility>
#include <vector>

namespace motif {
using LibraryVersions = std::vector<std::pair<std::string, std::string>>;
LibraryVersions ModelLibraryVersions();   ///< Eigen, FCL, urdfdom (model/)
LibraryVersions SolverLibraryVersions();  ///< Ipopt, NLopt (solver/)
LibraryVersions SimLibraryVersions();     ///< Bullet (sim/)
LibraryVersions ServiceLibraryVersions(); ///< Cyclone DDS (service/)
}  // namespace motif
