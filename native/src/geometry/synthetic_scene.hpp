// Synthetic marker views for the tests and the benchmark (header only, not part of the library's
// API): the paper's geometry by default, a 10 mm square marker with a 6 x 6 grid of points seen
// from about 100 mm by a 604 x 576 camera with f = 1024 px.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "geometry/camera.hpp"
#include "geometry/pose.hpp"

namespace semtwin::geometry::testing {

inline Camera paper_camera() {
  Camera c;
  c.fx = c.fy = 1024;
  c.cx = (604 - 1) / 2.0;
  c.cy = (576 - 1) / 2.0;
  return c;
}

// side x side grid spanning `size` mm, centred on the marker origin, z = 0.
inline Eigen::Matrix3Xd marker_grid(int side = 6, double size = 10.0) {
  Eigen::Matrix3Xd X(3, side * side);
  for (int r = 0; r < side; ++r)
    for (int c = 0; c < side; ++c)
      X.col(r * side + c) << -size / 2 + size * c / (side - 1), -size / 2 + size * r / (side - 1), 0.0;
  return X;
}

// camera_from_marker: a tilt of `tilt_deg` about an in-plane axis at `axis_deg`, a spin of
// `spin_deg` about the marker normal, the marker origin at (x, y, z) mm in the camera.
inline Pose make_pose(double tilt_deg, double axis_deg, double spin_deg, const Eigen::Vector3d& position) {
  const double d = M_PI / 180;
  const Eigen::Vector3d axis(std::cos(axis_deg * d), std::sin(axis_deg * d), 0);
  Pose p;
  p.R = (Eigen::AngleAxisd(tilt_deg * d, axis) * Eigen::AngleAxisd(spin_deg * d, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
  p.t = position;
  return p;
}

// Ideal-pixel projections of X under pose (no distortion applied unless the camera has some).
inline Eigen::Matrix2Xd project(const Camera& cam, const Pose& pose, const Eigen::Matrix3Xd& X) {
  Eigen::Matrix2Xd x(2, X.cols());
  for (Eigen::Index i = 0; i < X.cols(); ++i) {
    const Eigen::Vector3d p = pose * Eigen::Vector3d(X.col(i));
    x.col(i) = cam.pixel(cam.distort(p.head<2>() / p.z()));
  }
  return x;
}

// The sweep's random pose: tilt uniform in [-45, 45] deg about a random in-plane axis, any spin,
// marker at 100 +- 10 mm and anywhere it stays inside the image.
inline Pose random_paper_pose(std::mt19937_64& rng, double max_tilt_deg = 45) {
  std::uniform_real_distribution<double> tilt(-max_tilt_deg, max_tilt_deg), angle(0, 360), depth(90, 110),
      lateral(-1, 1);
  const double z = depth(rng);
  // Keep the marker's centre within the middle of the 604 x 576 frame (half-width 200 px).
  const double reach = 200.0 / 1024.0 * z;
  return make_pose(tilt(rng), angle(rng), angle(rng), {lateral(rng) * reach, lateral(rng) * reach, z});
}

inline Eigen::Matrix2Xd add_noise(const Eigen::Matrix2Xd& x, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0, sigma);
  Eigen::Matrix2Xd y = x;
  for (Eigen::Index i = 0; i < y.size(); ++i) y.data()[i] += g(rng);
  return y;
}

// The marker normal mirrored about the line of sight to the marker centre is where the other
// branch of the planar ambiguity puts it. A pose has flipped branch when its normal is nearer to
// that mirror than to the true normal and its rotation is off by more than `min_error_deg` (so
// that the noise of a near-frontal view, where the mirror is close to the truth, does not count).
inline bool flipped(const Pose& truth, const Pose& estimate, double min_error_deg = 5.0) {
  const Eigen::Vector3d n = truth.R.col(2), e = estimate.R.col(2);
  const Eigen::Vector3d v = truth.t.normalized();
  const Eigen::Vector3d mirrored = 2 * n.dot(v) * v - n;
  return e.dot(mirrored) > e.dot(n) && rotation_angle_deg(truth.R, estimate.R) > min_error_deg;
}

// A box 100 mm deep straddling the camera (half its corners behind it), and the pinhole views of
// its corners: what no pose with every point in front can reproduce.
struct Views {
  Eigen::Matrix3Xd object;
  Eigen::Matrix2Xd image;
};
inline Views box_straddling_the_camera(const Camera& cam) {
  Views v{Eigen::Matrix3Xd(3, 8), Eigen::Matrix2Xd(2, 8)};
  for (int i = 0; i < 8; ++i) v.object.col(i) << (i & 1 ? 5 : -5), (i & 2 ? 5 : -5), (i & 4 ? 50 : -50);
  const Pose truth = make_pose(0, 0, 0, {0.5, 0.3, 0});
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p = truth * Eigen::Vector3d(v.object.col(i));
    v.image.col(i) = cam.pixel(p.head<2>() / p.z());
  }
  return v;
}

}  // namespace semtwin::geometry::testing
