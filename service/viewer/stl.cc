#include "service/viewer/stl.h"

#include "model/error.h"
#include "model/safe_io.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

namespace motif::viewer {
namespace {

float ReadFloat(const char* p) {
  std::uint32_t u = static_cast<std::uint8_t>(p[0]) | static_cast<std::uint32_t>(static_cast<std::uint8_t>(p[1])) << 8 |
                    static_cast<std::uint32_t>(static_cast<std::uint8_t>(p[2])) << 16 |
                    static_cast<std::uint32_t>(static_cast<std::uint8_t>(p[3])) << 24;
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

TriangleMesh ParseBinary(const std::string& bytes, std::uint32_t n, const std::string& source) {
  TriangleMesh mesh;
  mesh.positions.reserve(static_cast<std::size_t>(n) * 9);
  for (std::uint32_t i = 0; i < n; ++i) {
    const char* rec = bytes.data() + 84 + static_cast<std::size_t>(i) * 50;
    for (int k = 0; k < 9; ++k) {
      const float v = ReadFloat(rec + 12 + 4 * k);
      if (!std::isfinite(v))
        throw InputError(source + ": triangle " + std::to_string(i) + ": expected finite vertex coordinates");
      mesh.positions.push_back(v);
    }
  }
  return mesh;
}

TriangleMesh ParseAscii(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  TriangleMesh mesh;
  std::string word;
  int vertices_in_loop = -1;
  long line_vertices = 0;
  while (in >> word) {
    if (word == "outer") {
      in >> word;  // "loop"
      vertices_in_loop = 0;
    } else if (word == "vertex") {
      if (vertices_in_loop < 0) throw InputError(source + ": \"vertex\" outside an \"outer loop\"");
      for (int k = 0; k < 3; ++k) {
        std::string number;
        if (!(in >> number)) throw InputError(source + ": vertex " + std::to_string(line_vertices) + ": expected 3 numbers");
        char* end = nullptr;
        const double v = std::strtod(number.c_str(), &end);
        if (end == number.c_str() || *end != '\0' || !std::isfinite(v))
          throw InputError(source + ": vertex " + std::to_string(line_vertices) + ": expected a finite number, got '" +
                           number + "'");
        mesh.positions.push_back(static_cast<float>(v));
      }
      ++vertices_in_loop;
      ++line_vertices;
    } else if (word == "endloop") {
      if (vertices_in_loop != 3)
        throw InputError(source + ": facet " + std::to_string(mesh.num_triangles()) + ": expected 3 vertices, got " +
                         std::to_string(vertices_in_loop));
      vertices_in_loop = -1;
    }
  }
  if (vertices_in_loop >= 0) throw InputError(source + ": truncated: a facet is not closed by \"endloop\"");
  return mesh;
}

}  // namespace

TriangleMesh ParseStl(const std::string& bytes, const std::string& source) {
  TriangleMesh mesh;
  bool binary = false;
  std::uint32_t n = 0;
  if (bytes.size() >= 84) {
    n = static_cast<std::uint8_t>(bytes[80]) | static_cast<std::uint32_t>(static_cast<std::uint8_t>(bytes[81])) << 8 |
        static_cast<std::uint32_t>(static_cast<std::uint8_t>(bytes[82])) << 16 |
        static_cast<std::uint32_t>(static_cast<std::uint8_t>(bytes[83])) << 24;
    binary = bytes.size() == 84 + 50 * static_cast<std::uint64_t>(n);
  }
  const bool ascii_header = bytes.compare(0, 5, "solid") == 0;
  if (binary) {
    mesh = ParseBinary(bytes, n, source);
  } else if (ascii_header) {
    mesh = ParseAscii(bytes, source);
  } else if (bytes.size() >= 84) {
    throw InputError(source + ": binary STL of " + std::to_string(n) + " triangles should have " +
                     std::to_string(84 + 50 * static_cast<std::uint64_t>(n)) + " bytes, got " +
                     std::to_string(bytes.size()));
  } else {
    throw InputError(source + ": expected an STL file (\"solid\" text or an 84-byte binary header), got " +
                     std::to_string(bytes.size()) + " bytes");
  }
  if (mesh.positions.empty()) throw InputError(source + ": the STL mesh has no triangles");
  return mesh;
}

TriangleMesh LoadStl(const std::string& path) {
  // Regular files only, at most limits::kMaxFileBytes (model/safe_io.h).
  return ParseStl(ReadInputFile(path, "mesh file"), path);
}

}  // namespace motif::viewer
