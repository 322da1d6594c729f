#include "geometry/grid_error.hpp"

#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "geometry/homography.hpp"

namespace semtwin::geometry {

double grid_transfer_error(const Eigen::Matrix3d& H, const Eigen::Matrix3d& Ht, ImageSize a, ImageSize b, int step) {
  if (step < 1) throw InvalidInput("grid_transfer_error: step must be at least 1 px");
  double sum = 0;
  long n = 0;
  for (int y = 0; y < a.height; y += step)
    for (int x = 0; x < a.width; x += step) {
      const Eigen::Vector2d p(x, y);
      const Eigen::Vector2d t = apply_homography(Ht, p);
      if (!(t.x() >= 0 && t.y() >= 0 && t.x() < b.width && t.y() < b.height)) continue;
      sum += (apply_homography(H, p) - t).norm();  // NaN if H sends p to infinity
      ++n;
    }
  return n ? sum / double(n) : std::numeric_limits<double>::quiet_NaN();
}

double symmetric_grid_error(const Eigen::Matrix3d& H, const Eigen::Matrix3d& Ht, ImageSize a, ImageSize b, int step) {
  const double inf = std::numeric_limits<double>::infinity();
  if (!H.allFinite() || !Ht.allFinite() || !(std::abs(H.determinant()) >= 1e-12)) return inf;
  const double e = 0.5 * (grid_transfer_error(H, Ht, a, b, step) + grid_transfer_error(H.inverse(), Ht.inverse(), b, a, step));
  return std::isfinite(e) ? e : inf;
}

}  // namespace semtwin::geometry
