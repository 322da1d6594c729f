// Triangle meshes read from STL (binary or ASCII), Wavefront OBJ and PLY (ASCII or binary
// little-endian) files, for the collision world. Coordinates are scaled to mm on reading.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace semtwin {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;  // indices into vertices
};

// Throws InvalidInput naming the file (and line or element where it helps) if the file cannot be
// read, is malformed, has indices out of range, non-finite coordinates or no triangles at all.
// Polygons with more than three corners are split into a fan of triangles.
TriangleMesh load_mesh(const std::string& path, double scale = 1.0);
// The same from a file's bytes in memory: `format` is "stl", "obj" or "ply", `name` the name errors
// give it.
TriangleMesh parse_mesh(const std::string& data, const std::string& format, const std::string& name,
                        double scale = 1.0);

}  // namespace semtwin
