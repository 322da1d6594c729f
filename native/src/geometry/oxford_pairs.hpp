// The geometry benchmarks' helpers for the Oxford affine pairs (tests/data: image 1 to N and
// the true homography H1toNp of each): reading a true homography, and a homography's error against
// it over a grid of points.
#pragma once

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "geometry/homography.hpp"

namespace semtwin::geometry::oxford_pairs {

// The 3x3 matrix of an Oxford H1toNp file (row-major, white-space separated).
inline Eigen::Matrix3d read_matrix3(const std::string& path) {
  std::ifstream f(path);
  Eigen::Matrix3d H;
  for (int i = 0; i < 9; ++i) f >> H(i / 3, i % 3);
  if (!f) throw std::runtime_error("cannot read " + path);
  return H;
}

// Mean |H x - Ht x| over a grid of step_px of an a-sized image whose true images fall in a
// b-sized one; NaN where none does.
inline double grid_error(const Eigen::Matrix3d& H, const Eigen::Matrix3d& Ht, cv::Size a, cv::Size b, int step_px) {
  double sum = 0;
  int n = 0;
  for (int y = 0; y < a.height; y += step_px)
    for (int x = 0; x < a.width; x += step_px) {
      const Eigen::Vector2d t = apply_homography(Ht, {x, y});
      if (!(t.x() >= 0 && t.y() >= 0 && t.x() < b.width && t.y() < b.height)) continue;
      sum += (apply_homography(H, {x, y}) - t).norm();
      ++n;
    }
  return n ? sum / n : NAN;
}

}  // namespace semtwin::geometry::oxford_pairs
