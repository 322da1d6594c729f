// Mesh files that once read out of bounds, hung or converted out-of-range floats to int (found by
// review and by fuzz_mesh; docs/reliability.md): each is now refused with a message naming it.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "collision/mesh_loader.hpp"
#include "core/error.hpp"

namespace semtwin {
namespace {

std::string error_of(const std::string& data, const std::string& format) {
  try {
    parse_mesh(data, format, "hostile." + format);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

const std::string kTriangleHeader =
    "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header";

TEST(MeshLoaderHostileInput, PlyHeaderEndingTheFileHasNoData) {
  // No newline after end_header: tellg gave -1 and the binary reader started at byte 2^64 - 1.
  EXPECT_NE(error_of(kTriangleHeader, "ply").find("more than the data holds"), std::string::npos)
      << error_of(kTriangleHeader, "ply");
}

TEST(MeshLoaderHostileInput, PlyCountsBeyondTheDataAreRefusedAtOnce) {
  // "-1" read as 2^64 - 1, and elements without properties looped over nothing for ever.
  const std::string negative = "ply\nformat ascii 1.0\nelement vertex -1\nproperty float x\nend_header\n";
  EXPECT_NE(error_of(negative, "ply").find("bad element line"), std::string::npos) << error_of(negative, "ply");
  const std::string empty_element = "ply\nformat ascii 1.0\nelement junk 1000000000000\nend_header\n";
  EXPECT_NE(error_of(empty_element, "ply").find("element 'junk' has no properties"), std::string::npos);
  const std::string too_many = "ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\nend_header\n1\n";
  EXPECT_NE(error_of(too_many, "ply").find("claims 1000000000000 entries"), std::string::npos);
}

TEST(MeshLoaderHostileInput, PlyIndicesMustBeWholeVertexNumbers) {
  // Float indices of 1e30 or NaN were cast to int (undefined; UBSan: float-cast-overflow).
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar float vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  EXPECT_NE(error_of(header + "3 0 1 1e30\n", "ply").find("face 0: index"), std::string::npos)
      << error_of(header + "3 0 1 1e30\n", "ply");
  EXPECT_NE(error_of(header + "3 0 1 0.5\n", "ply").find("is not a vertex index"), std::string::npos);
  EXPECT_NE(error_of(header + "3 0 1 -1\n", "ply").find("is not a vertex index"), std::string::npos);
  EXPECT_EQ(error_of(header + "3 0 1 2\n", "ply"), "");
  // A float list length of NaN was cast too.
  std::string binary =
      "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  binary.append(reinterpret_cast<const char*>(&nan), 4);
  EXPECT_NE(error_of(binary, "ply").find("bad list length"), std::string::npos) << error_of(binary, "ply");
}

TEST(MeshLoaderHostileInput, ParseMeshNamesTheFormatItWasGiven) {
  EXPECT_NE(error_of("solid x\nendsolid x\n", "step").find("hostile.step: mesh format must be stl, obj or ply"),
            std::string::npos);
  EXPECT_NE(error_of("", "stl").find("not an STL file"), std::string::npos);
  EXPECT_NE(error_of("", "obj").find("no triangles"), std::string::npos);
  EXPECT_NE(error_of("", "ply").find("not a PLY file"), std::string::npos);
}

}  // namespace
}  // namespace semtwin
