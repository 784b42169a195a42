#pragma once
/// Versions of the libraries sim/ links (model/versions.h).
#include "model/versions.h"

namespace motif {
LibraryVersions SimLibraryVersions();  ///< Bullet
}  // namespace motif
