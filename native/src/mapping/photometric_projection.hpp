// The photometric step's projection: the measured pixel (distortion applied) of a point in the
// camera's frame, the pixel the frame and the template are read at. Promises the pixel OpenCV's
// projectPoints gives with the same intrinsics and distortion; undefined for z <= 0 (callers test
// that first).
#pragma once

#include <Eigen/Core>

#include "geometry/camera.hpp"

namespace semtwin::mapping::photometric {

inline Eigen::Vector2d project(const geometry::Camera& camera, const Eigen::Vector3d& c) {
  return camera.pixel(camera.distort(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z())));
}

}  // namespace semtwin::mapping::photometric
