#include "geometry/camera.hpp"

#include <cmath>

#include "core/error.hpp"

namespace semtwin::geometry {

Camera Camera::from_matrix(const Eigen::Matrix3d& K, const Distortion& d) {
  if (!K.allFinite()) throw InvalidInput("camera K: entries must be finite");
  if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1)
    throw InvalidInput("camera K: must be upper triangular with K[2,2] == 1");
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0)) throw InvalidInput("camera K: focal lengths must be positive");
  if (!std::isfinite(d.k1) || !std::isfinite(d.k2) || !std::isfinite(d.p1) || !std::isfinite(d.p2) ||
      !std::isfinite(d.k3))
    throw InvalidInput("camera distortion: coefficients must be finite");
  Camera c;
  c.fx = K(0, 0);
  c.fy = K(1, 1);
  c.cx = K(0, 2);
  c.cy = K(1, 2);
  c.skew = K(0, 1);
  c.distortion = d;
  return c;
}

Eigen::Matrix3d Camera::matrix() const {
  Eigen::Matrix3d K;
  K << fx, skew, cx, 0, fy, cy, 0, 0, 1;
  return K;
}

Eigen::Vector2d Camera::normalised(const Eigen::Vector2d& p) const {
  const double y = (p.y() - cy) / fy;
  return {(p.x() - cx - skew * y) / fx, y};
}

Eigen::Vector2d Camera::undistort(const Eigen::Vector2d& m) const {
  if (!distortion.any()) return m;
  Eigen::Vector2d n = m;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector2d step = m - distort(n);
    n += step;
    if (step.squaredNorm() < 1e-24) break;
  }
  return n;
}

Eigen::Vector2d Camera::ideal_pixel(const Eigen::Vector2d& p) const {
  if (!distortion.any()) return p;
  return pixel(undistort(normalised(p)));
}

}  // namespace semtwin::geometry
