#include "sim/versions.h"

#include <LinearMath/btScalar.h>

namespace motif {
LibraryVersions SimLibraryVersions() {
  const int v = btGetVersion();
  return {{"Bullet", std::to_string(v / 100) + "." + std::to_string(v % 100) +
                         (sizeof(btScalar) == 8 ? " (double precision)" : " (single precision)")}};
}
}  // namespace motif
