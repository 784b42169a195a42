#include "service/versions.h"

#include <dds/version.h>

namespace motif {
LibraryVersions ServiceLibraryVersions() { return {{"Cyclone DDS", DDS_VERSION}}; }
}  // namespace motif
