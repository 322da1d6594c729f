// The geometry benchmarks' helpers for the Oxford affine pairs (tests/data: image 1 to N and
// the true homography H1toNp of each): reading a true homography (its error over a grid of points:
// geometry/grid_error.hpp).
#pragma once

#include <fstream>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace semtwin::geometry::oxford_pairs {

// The 3x3 matrix of an Oxford H1toNp file (row-major, white-space separated).
inline Eigen::Matrix3d read_matrix3(const std::string& path) {
  std::ifstream f(path);
  Eigen::Matrix3d H;
  for (int i = 0; i < 9; ++i) f >> H(i / 3, i % 3);
  if (!f) throw std::runtime_error("cannot read " + path);
  return H;
}

}  // namespace semtwin::geometry::oxford_pairs
