#pragma once
/// STL meshes (binary and ASCII) for the viewer.
///
/// A binary STL is an 80-byte header, a little-endian uint32 triangle count n and n records of
/// 50 bytes (normal, three vertices as float32 xyz, a uint16 attribute); its size must be
/// exactly 84 + 50 n bytes. An ASCII STL starts with "solid" and lists "facet … outer loop
/// vertex x y z ×3 endloop endfacet". A file that starts with "solid" but has the exact binary
/// size is read as binary (some exporters write "solid" into the binary header).
#include <string>
#include <vector>

namespace motif::viewer {

/// Triangles as a flat list of vertex coordinates in the mesh file's units:
/// 9 floats per triangle (x0 y0 z0 x1 y1 z1 x2 y2 z2).
struct TriangleMesh {
  std::vector<float> positions;
  int num_triangles() const { return static_cast<int>(positions.size() / 9); }
};

/// Reads an STL file. Throws InputError naming the file for a missing file, a truncated or
/// malformed file, a non-finite coordinate or an empty mesh.
TriangleMesh LoadStl(const std::string& path);
/// Same from the file's bytes; `source` names it in messages.
TriangleMesh ParseStl(const std::string& bytes, const std::string& source);

}  // namespace motif::viewer
