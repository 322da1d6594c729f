// A pinhole camera with OpenCV's conventions (x right, y down, z forward, pixel centres at integers)
// and OpenCV's five-coefficient distortion (k1 k2 p1 p2 k3). Geometry code works on "ideal"
// pixels: distortion is removed once, up front, by undistort(); after that K alone applies.
#pragma once

#include <Eigen/Core>

namespace semtwin::geometry {

struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool any() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }
};

struct Camera {
  double fx = 1, fy = 1, cx = 0, cy = 0, skew = 0;
  Distortion distortion;

  // From a 3x3 K (upper triangular, K(2,2) == 1) and optional distortion. Throws InvalidInput when
  // K is not finite, not upper triangular, has non-positive focal lengths or K(2,2) != 1.
  static Camera from_matrix(const Eigen::Matrix3d& K, const Distortion& distortion = {});
  Eigen::Matrix3d matrix() const;

  // Ideal pixel (no distortion) <-> normalised image coordinates (x/z, y/z).
  // pixel() and distort() are defined here, inline: per-pixel loops (the photometric step
  // projects thousands of points per iteration) spent a tenth of their time calling them.
  Eigen::Vector2d normalised(const Eigen::Vector2d& ideal_px) const;
  Eigen::Vector2d pixel(const Eigen::Vector2d& n) const { return {fx * n.x() + skew * n.y() + cx, fy * n.y() + cy}; }
  // Distortion applied to / removed from normalised coordinates. undistort() iterates the inverse
  // to 1e-12 (at most 20 fixed-point steps) and is exact for a camera without distortion.
  Eigen::Vector2d distort(const Eigen::Vector2d& n) const {
    const Distortion& d = distortion;
    const double x = n.x(), y = n.y(), r2 = x * x + y * y;
    const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
    return {x * radial + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x),
            y * radial + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y};
  }
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted_normalised) const;
  // Measured pixel -> ideal pixel (distortion removed).
  Eigen::Vector2d ideal_pixel(const Eigen::Vector2d& measured_px) const;
};

}  // namespace semtwin::geometry
