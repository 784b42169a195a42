#pragma once
/// COLLADA (.dae) meshes for the collision model, read with assimp (Debian's libassimp-dev 5.2).
///
/// ReadColladaVertices returns every vertex of every mesh the document's node tree instantiates,
/// in the document's own coordinates (metres times its <unit meter="…">), each node's
/// transform applied. The document's <up_axis> is not turned into assimp's Y-up: a URDF
/// places the mesh in its link frame as written (ROS's COLLADA meshes say Z_UP and mean the
/// link's z). The file is read through ReadInputFile (a regular file, at most 64 MiB).
/// Throws InputError naming the file: cannot be read, not COLLADA (assimp's message), no
/// mesh vertices, or a vertex that is not finite or beyond ±1000 m.
#include "model/model.h"

#include <string>
#include <vector>

namespace motif {

std::vector<Vec3> ReadColladaVertices(const std::string& path);

/// The assimp version, "5.2.5".
std::string AssimpVersion();

}  // namespace motif
