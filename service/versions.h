#pragma once
/// Versions of the libraries service/ links (model/versions.h).
#include "model/versions.h"

namespace motif {
LibraryVersions ServiceLibraryVersions();  ///< Cyclone DDS
}  // namespace motif
