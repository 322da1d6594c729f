#include "collision/mesh_loader.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/error.hpp"
#include "core/scratch_dir.hpp"

namespace semtwin {
namespace {

std::string temp_file(const std::string& name, const std::string& contents) {
  const auto dir = scratch_dir("semtwin_mesh_loader_test");
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path, std::ios::binary) << contents;
  return path;
}

// A unit tetrahedron (0,0,0) (1,0,0) (0,1,0) (0,0,1) as a binary STL.
std::string binary_stl() {
  const float v[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const int faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  std::string data(80, ' ');
  const std::uint32_t n = 4;
  data.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& f : faces) {
    const float normal[3] = {0, 0, 0};
    data.append(reinterpret_cast<const char*>(normal), 12);
    for (int k = 0; k < 3; ++k) data.append(reinterpret_cast<const char*>(v[f[k]]), 12);
    data.append(2, '\0');
  }
  return data;
}

std::string error_of(const std::string& path) {
  try {
    load_mesh(path);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

TEST(MeshLoader, BinaryStlIsScaled) {
  const TriangleMesh m = load_mesh(temp_file("tet.stl", binary_stl()), 2.0);
  ASSERT_EQ(m.triangles.size(), 4u);
  ASSERT_EQ(m.vertices.size(), 12u);
  Eigen::Vector3d top = Eigen::Vector3d::Zero();
  for (const auto& v : m.vertices) top = top.cwiseMax(v);
  EXPECT_EQ(top, Eigen::Vector3d(2, 2, 2));
}

TEST(MeshLoader, AsciiStl) {
  const std::string text =
      "solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n"
      "  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 1\n   vertex 1 0 1\n"
      "   vertex 0 1 1.5\n  endloop\n endfacet\nendsolid t\n";
  const TriangleMesh m = load_mesh(temp_file("two.stl", text));
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_DOUBLE_EQ(m.vertices[m.triangles[1][2]].z(), 1.5);
  EXPECT_NE(error_of(temp_file("short.stl", "solid t\n facet normal 0 0 1\n vertex 0 0 0\n endfacet\n")).find("three vertices"),
            std::string::npos);
}

TEST(MeshLoader, ObjPolygonsBecomeFansAndNegativeIndicesCountBack) {
  const std::string text =
      "# a unit square and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n"
      "v 0 0 5\nf -1 1/7 2/7/1\n";
  const TriangleMesh m = load_mesh(temp_file("square.obj", text));
  ASSERT_EQ(m.triangles.size(), 3u);
  EXPECT_EQ(m.triangles[0], (std::array<int, 3>{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (std::array<int, 3>{0, 2, 3}));
  EXPECT_EQ(m.triangles[2], (std::array<int, 3>{4, 0, 1}));
  EXPECT_NE(error_of(temp_file("bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n")).find("line 3: face index 3 refers to no vertex"),
            std::string::npos)
      << error_of(temp_file("bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n"));
  EXPECT_NE(error_of(temp_file("word.obj", "v 0 0 0\nf 1 x 1\n")).find("bad face corner 'x'"), std::string::npos);
}

TEST(MeshLoader, PlyAsciiAndBinary) {
  const std::string header_ascii =
      "ply\nformat ascii 1.0\ncomment c\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const TriangleMesh a = load_mesh(temp_file("quad.ply", header_ascii + "0 0 0 9\n1 0 0 9\n1 1 3 9\n0 1 0 9\n4 0 1 2 3\n"));
  ASSERT_EQ(a.triangles.size(), 2u);
  EXPECT_DOUBLE_EQ(a.vertices[2].z(), 3.0);

  std::string bin =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n";
  const double v[9] = {0, 0, 0, 2, 0, 0, 0, 2, 0.5};
  bin.append(reinterpret_cast<const char*>(v), sizeof v);
  bin.push_back(3);
  const std::uint32_t f[3] = {0, 1, 2};
  bin.append(reinterpret_cast<const char*>(f), sizeof f);
  const TriangleMesh b = load_mesh(temp_file("tri.ply", bin));
  ASSERT_EQ(b.triangles.size(), 1u);
  EXPECT_DOUBLE_EQ(b.vertices[2].z(), 0.5);
  EXPECT_NE(error_of(temp_file("cut.ply", bin.substr(0, bin.size() - 5))).find("binary data ends early"), std::string::npos);
}

TEST(MeshLoader, UnreadableFilesNameThemselves) {
  EXPECT_NE(error_of("/nonexistent/part.stl").find("/nonexistent/part.stl: cannot read the mesh file"), std::string::npos);
  const std::string garbage = temp_file("garbage.stl", "this is not a mesh at all");
  EXPECT_NE(error_of(garbage).find(garbage + ": not an STL file"), std::string::npos) << error_of(garbage);
  EXPECT_NE(error_of(temp_file("empty.obj", "# nothing\nv 0 0 0\n")).find("no triangles"), std::string::npos);
  EXPECT_NE(error_of(temp_file("word.obj", "v zero 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")).find("line 1: expected three"),
            std::string::npos);
  std::string nan_stl = binary_stl();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan_stl[84 + 12], &nan, 4);
  EXPECT_NE(error_of(temp_file("nan.stl", nan_stl)).find("non-finite"), std::string::npos);
  EXPECT_NE(error_of(temp_file("part.step", "x")).find("must be .stl, .obj or .ply"), std::string::npos);
}

}  // namespace
}  // namespace semtwin
