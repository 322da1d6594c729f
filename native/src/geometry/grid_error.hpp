// How far an estimated homography is from a true one, measured where it matters: over a regular
// grid of pixels of the first image whose true images fall inside the second. Used by the
// real-pair benchmarks and tests (homography_real_pairs, geometry_benchmark, the Oxford tests).
#pragma once

#include <Eigen/Core>

namespace semtwin::geometry {

struct ImageSize {
  int width = 0, height = 0;
};

// Mean |H p - Ht p| over the grid points p = (x, y), x = 0, step, 2 step, ... < a.width (y the
// same in a.height), whose true image Ht p lies inside b ([0, width) x [0, height)). NaN when no
// grid point does, or H maps one of them to infinity; step must be positive (InvalidInput).
double grid_transfer_error(const Eigen::Matrix3d& H, const Eigen::Matrix3d& Ht, ImageSize a, ImageSize b, int step);

// The symmetric version: the mean of grid_transfer_error of H from a into b and of H^-1 from b
// into a. Infinite when H is not finite, (nearly) singular, or either way has no valid figure.
double symmetric_grid_error(const Eigen::Matrix3d& H, const Eigen::Matrix3d& Ht, ImageSize a, ImageSize b, int step);

}  // namespace semtwin::geometry
