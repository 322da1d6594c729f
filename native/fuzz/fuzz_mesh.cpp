// Fuzzes the mesh loader (collision/mesh_loader.cpp): STL (binary and ASCII), OBJ and PLY (ASCII
// and binary). The format is sniffed from the bytes as a file's extension would give it, so the
// corpus holds plain mesh files. An accepted mesh must have triangles whose indices are in range
// and finite vertices.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "collision/mesh_loader.hpp"
#include "core/error.hpp"

namespace {

std::string format_of(const std::string& bytes) {
  if (bytes.rfind("ply", 0) == 0) return "ply";
  if (bytes.rfind("solid", 0) == 0) return "stl";
  if (bytes.rfind("v ", 0) == 0 || bytes.rfind("#", 0) == 0 || bytes.find("\nv ") != std::string::npos) return "obj";
  return "stl";  // binary: an 80-byte header of anything
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const semtwin::TriangleMesh mesh = semtwin::parse_mesh(bytes, format_of(bytes), "fuzz", 2.0);
    for (const auto& t : mesh.triangles)
      for (int i : t)
        if (i < 0 || i >= static_cast<int>(mesh.vertices.size())) {
          std::fprintf(stderr, "accepted mesh has index %d of %zu vertices\n", i, mesh.vertices.size());
          std::abort();
        }
    for (const auto& v : mesh.vertices)
      if (!v.allFinite()) std::abort();
  } catch (const semtwin::InvalidInput&) {
  }
  return 0;
}
