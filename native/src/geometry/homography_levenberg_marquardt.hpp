// Levenberg-Marquardt on a homography's first eight entries (H(2,2) held at 1), for any least-
// squares cost over point pairs: the loop the reprojection fit (refine_homography) and the Sampson
// fit (refine_homography_sampson) share. Each gives its cost and when a change is negligible.
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace semtwin::geometry {

using HomographyNormalMatrix = Eigen::Matrix<double, 8, 8>;
using HomographyNormalVector = Eigen::Matrix<double, 8, 1>;

// linearise(h, JtJ, Jtr) -> the cost at h, and its normal equations when JtJ is not null.
// negligible(cost) -> the decrease not worth a step: a step predicted to gain less is not taken,
// and the fit ends after a step that gained less than gain_multiple times it. Trial steps are
// scored without derivatives; they are computed only to go on. None when the cost at the start H
// is not finite.
template <typename Linearise, typename Negligible>
std::optional<Eigen::Matrix3d> levenberg_marquardt_homography(Eigen::Matrix3d H, const Linearise& linearise,
                                                              const Negligible& negligible, double gain_multiple,
                                                              int iterations) {
  HomographyNormalMatrix JtJ;
  HomographyNormalVector Jtr;
  double cost = linearise(H, &JtJ, &Jtr);
  if (!std::isfinite(cost)) return std::nullopt;
  double lambda = 1e-4;
  for (int it = 0; it < iterations; ++it) {
    HomographyNormalMatrix A = JtJ;
    A.diagonal() *= (1 + lambda);
    const HomographyNormalVector step = A.ldlt().solve(-Jtr);
    if (!step.allFinite()) break;
    const double predicted = -(step.dot(Jtr) + 0.5 * step.dot(JtJ * step));
    if (predicted < negligible(cost)) break;
    Eigen::Matrix3d Hn = H;
    for (int k = 0; k < 8; ++k) Hn(k / 3, k % 3) += step(k);
    const double cn = linearise(Hn, nullptr, nullptr);
    if (cn < cost) {
      const double gain = cost - cn;
      H = Hn, cost = cn;
      lambda = std::max(lambda * 0.1, 1e-10);
      if (gain < gain_multiple * negligible(cost) || it + 1 == iterations) break;
      cost = linearise(H, &JtJ, &Jtr);
    } else {
      lambda *= 10;
      if (lambda > 1e6) break;
    }
  }
  return H;
}

}  // namespace semtwin::geometry
