#pragma once
/// Versions of the libraries solver/ links (model/versions.h).
#include "model/versions.h"

namespace motif {
LibraryVersions SolverLibraryVersions();  ///< Ipopt, NLopt
}  // namespace motif
