#include "geometry/sampson_refinement.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "geometry/homography.hpp"

namespace semtwin::geometry {

namespace {

// One match's Sampson terms. With r the two DLT residuals and C = J J^T (J their derivatives by
// the match's coordinates in pixels), the error is r^T C^-1 r. C = L diag(p, q) L^T with L unit
// lower triangular (no square roots: this runs for every inlier at every step), so the error is
// y1^2 / p + y2^2 / q with y = L^-1 r, and y's derivatives by the 8 free entries of H, with C held
// fixed (the usual Gauss-Newton treatment of the Sampson error), are G = L^-1 dr/dh.
struct SampsonTerms {
  double y1, y2, w1, w2;  // y and the weights 1 / p, 1 / q
  double G1[8], G2[8];
  bool ok = false;
  double error2() const { return y1 * y1 * w1 + y2 * y2 * w2; }
};

inline SampsonTerms sampson_terms(const Eigen::Matrix3d& H, double x, double y, double u, double v, double ks,
                                  double kd, bool with_jacobian) {
  SampsonTerms t;
  const double a = H(0, 0) * x + H(0, 1) * y + H(0, 2);
  const double b = H(1, 0) * x + H(1, 1) * y + H(1, 2);
  const double c = H(2, 0) * x + H(2, 1) * y + H(2, 2);
  // r = (u c - a, v c - b): zero when (u, v) = H (x, y).
  const double r1 = u * c - a, r2 = v * c - b;
  // d r / d(x, y) (per source pixel: times ks) and d r / d(u, v) = c I (per destination pixel: kd).
  const double r1x = (u * H(2, 0) - H(0, 0)) * ks, r1y = (u * H(2, 1) - H(0, 1)) * ks;
  const double r2x = (v * H(2, 0) - H(1, 0)) * ks, r2y = (v * H(2, 1) - H(1, 1)) * ks;
  const double cd2 = c * kd * c * kd;
  const double A = r1x * r1x + r1y * r1y + cd2, B = r1x * r2x + r1y * r2y, D = r2x * r2x + r2y * r2y + cd2;
  t.w1 = 1 / A;
  const double l = B * t.w1;
  t.w2 = 1 / (D - l * B);
  t.y1 = r1;
  t.y2 = r2 - l * r1;
  t.ok = A > 0 && t.w2 > 0 && std::isfinite(t.error2());
  if (with_jacobian) {
    const double g1[8] = {-x, -y, -1, 0, 0, 0, u * x, u * y};
    const double g2[8] = {0, 0, 0, -x, -y, -1, v * x, v * y};
    for (int k = 0; k < 8; ++k) t.G1[k] = g1[k], t.G2[k] = g2[k] - l * g1[k];
  }
  return t;
}

}  // namespace

Eigen::VectorXd sampson_squared_errors(const Eigen::Matrix3d& H, const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst,
                               double src_scale, double dst_scale) {
  Eigen::VectorXd out(src.cols());
  for (Eigen::Index i = 0; i < src.cols(); ++i) {
    const SampsonTerms t = sampson_terms(H, src(0, i), src(1, i), dst(0, i), dst(1, i), src_scale, dst_scale, false);
    out(i) = t.ok ? t.error2() : INFINITY;
  }
  return out;
}

Eigen::Matrix3d refine_homography_sampson(const Eigen::Matrix3d& H0, const Eigen::Matrix2Xd& src,
                                          const Eigen::Matrix2Xd& dst, double src_scale, double dst_scale,
                                          int iterations) {
  using Mat8 = Eigen::Matrix<double, 8, 8>;
  using Vec8 = Eigen::Matrix<double, 8, 1>;
  // A pixel is `scale` units of the scaled frame: derivatives by a pixel are scale times larger.
  const double ks = src_scale, kd = dst_scale;
  Eigen::Matrix3d H = normalise_homography(H0);
  if (src.cols() < 4 || !H.allFinite()) return H0;
  auto linearise = [&](const Eigen::Matrix3d& h, Mat8* JtJ, Vec8* Jtr) -> double {
    double cost = 0;
    if (JtJ) JtJ->setZero(), Jtr->setZero();
    for (Eigen::Index i = 0; i < src.cols(); ++i) {
      const SampsonTerms t = sampson_terms(h, src(0, i), src(1, i), dst(0, i), dst(1, i), ks, kd, JtJ != nullptr);
      if (!t.ok) return INFINITY;
      cost += t.error2();
      if (!JtJ) continue;
      double* M = JtJ->data();
      const double a1 = t.y1 * t.w1, a2 = t.y2 * t.w2;
      for (int c = 0; c < 8; ++c) {
        const double h1 = t.G1[c] * t.w1, h2 = t.G2[c] * t.w2;
        for (int r = 0; r <= c; ++r) M[c * 8 + r] += h1 * t.G1[r] + h2 * t.G2[r];
        (*Jtr)(c) += t.G1[c] * a1 + t.G2[c] * a2;
      }
    }
    if (JtJ)
      for (int c = 0; c < 8; ++c)
        for (int r = c + 1; r < 8; ++r) (*JtJ)(r, c) = (*JtJ)(c, r);
    return cost;
  };
  Mat8 JtJ;
  Vec8 Jtr;
  double cost = linearise(H, &JtJ, &Jtr);
  if (!std::isfinite(cost)) return H0;
  // The cost is a sum of n squared errors of about cost / n each; a change of less than a
  // thousandth of one of them moves H by a few hundredths of its standard error at most.
  auto negligible = [&]() { return 1e-3 * cost / double(src.cols()); };
  double lambda = 1e-4;
  for (int it = 0; it < iterations; ++it) {
    Mat8 A = JtJ;
    A.diagonal() *= (1 + lambda);
    const Vec8 step = A.ldlt().solve(-Jtr);
    if (!step.allFinite()) break;
    const double predicted = -(step.dot(Jtr) + 0.5 * step.dot(JtJ * step));
    if (predicted < negligible()) break;
    Eigen::Matrix3d Hn = H;
    for (int k = 0; k < 8; ++k) Hn(k / 3, k % 3) += step(k);
    // The trial is scored without derivatives (most trials are the last: from a least-squares
    // start, Gauss-Newton is within the noise after one step); they are computed only to go on.
    const double cn = linearise(Hn, nullptr, nullptr);
    if (cn < cost) {
      const double gain = cost - cn;
      H = Hn, cost = cn;
      lambda = std::max(lambda * 0.1, 1e-10);
      // Near the optimum each step gains about the square of the last one's share: a step that
      // gained under 10 negligible units leaves less than one for the next.
      if (gain < 10 * negligible() || it + 1 == iterations) break;
      cost = linearise(H, &JtJ, &Jtr);
    } else {
      lambda *= 10;
      if (lambda > 1e6) break;
    }
  }
  return H;
}

}  // namespace semtwin::geometry
