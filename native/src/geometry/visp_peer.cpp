#include "geometry/visp_peer.hpp"

#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/vision/vpHomography.h>
#include <visp3/vision/vpPose.h>

namespace semtwin::bench {

bool visp_pose(const Eigen::Matrix3Xd& X, const Eigen::Matrix2Xd& m, bool virtual_vs, Eigen::Matrix3d* R,
               Eigen::Vector3d* t) {
  try {
    vpPose pose;
    for (Eigen::Index i = 0; i < X.cols(); ++i) {
      vpPoint p(X(0, i) * 1e-3, X(1, i) * 1e-3, X(2, i) * 1e-3);
      p.set_x(m(0, i));
      p.set_y(m(1, i));
      pose.addPoint(p);
    }
    vpHomogeneousMatrix cMo;
    pose.computePose(virtual_vs ? vpPose::DEMENTHON_VIRTUAL_VS : vpPose::DEMENTHON, cMo);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) (*R)(r, c) = cMo[r][c];
      (*t)(r) = cMo[r][3] * 1e3;
    }
    return true;
  } catch (...) {
    return false;
  }
}

bool visp_homography(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst, int method, double thr,
                     Eigen::Matrix3d* H) {
  try {
    const std::size_t n = std::size_t(src.cols());
    std::vector<double> xb(n), yb(n), xa(n), ya(n);
    for (std::size_t i = 0; i < n; ++i) xb[i] = src(0, i), yb[i] = src(1, i), xa[i] = dst(0, i), ya[i] = dst(1, i);
    vpHomography aHb;
    std::vector<bool> inliers;
    double residual = 0;
    if (method == 0) vpHomography::DLT(xb, yb, xa, ya, aHb, true);
    else if (method == 1) {
      if (!vpHomography::ransac(xb, yb, xa, ya, aHb, inliers, residual, unsigned(n / 4), thr, true)) return false;
    } else vpHomography::robust(xb, yb, xa, ya, aHb, inliers, residual, 0.4, 4, true);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) (*H)(r, c) = aHb[r][c];
    *H /= (*H)(2, 2);
    return H->allFinite();
  } catch (...) {
    return false;
  }
}

}  // namespace semtwin::bench
