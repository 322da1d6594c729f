#include "geometry/sampson_refinement.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "geometry/homography.hpp"
#include "geometry/homography_levenberg_marquardt.hpp"

namespace semtwin::geometry {

namespace {

// One match's Sampson terms. With r the two DLT residuals and C = J J^T (J their derivatives by
// the match's coordinates in pixels), the error is r^T C^-1 r. C = L diag(p, q) L^T with L unit
// lower triangular, L = [1 0; l 1] (no square roots: this runs for every inlier at every step), so
// the error is y1^2 / p + y2^2 / q with y = L^-1 r = (r1, r2 - l r1). y's derivatives by the 8 free
// entries of H, with C held fixed (the usual Gauss-Newton treatment of the Sampson error), are
// G1 = g1 and G2 = g2 - l g1, g1 and g2 those of r (NormalSums below uses their structure).
struct SampsonTerms {
  double y1, y2, w1, w2, l;  // y, the weights 1 / p, 1 / q, and L's entry
  bool ok = false;
  double error2() const { return y1 * y1 * w1 + y2 * y2 * w2; }
};

inline SampsonTerms sampson_terms(const Eigen::Matrix3d& H, double x, double y, double u, double v, double ks,
                                  double kd) {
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
  t.l = B * t.w1;
  t.w2 = 1 / (D - t.l * B);
  t.y1 = r1;
  t.y2 = r2 - t.l * r1;
  t.ok = A > 0 && t.w2 > 0 && std::isfinite(t.error2());
  return t;
}

// The Gauss-Newton normal equations sum_i (w1 G1 G1^T + w2 G2 G2^T), sum_i (w1 y1 G1 + w2 y2 G2)
// from their structure rather than 8 x 8 outer products. With p = (x, y, 1), q = (x, y),
//   g1 = (-p, 0, u q),  g2 = (0, -p, v q),  G1 = g1,  G2 = g2 - l g1,
// the matrix is sum alpha g1 g1^T + beta g2 g2^T + gamma (g1 g2^T + g2 g1^T) with alpha = w1 + w2 l^2,
// beta = w2, gamma = -w2 l: blocks of p p^T weighted by alpha, gamma, beta; of p q^T by
// -(alpha u + gamma v) and -(beta v + gamma u); of q q^T by alpha u^2 + beta v^2 + 2 gamma u v. Each
// is a weighted sum of the six monomials xx xy x yy y 1: 36 multiply-adds a match for the matrix
// instead of about 90 for the upper triangles of two rank-one updates.
// The gradient: rho1 = w1 y1 - l w2 y2, rho2 = w2 y2 give (-rho1 p, -rho2 p, (rho1 u + rho2 v) q).
struct NormalSums {
  double m[6][6] = {};  // weights alpha, gamma, beta, delta, epsilon, phi x monomials
  double g[8] = {};
  void add(const SampsonTerms& t, double x, double y, double u, double v) {
    const double mono[6] = {x * x, x * y, x, y * y, y, 1};
    const double gamma = -t.w2 * t.l, alpha = t.w1 - gamma * t.l, beta = t.w2;
    const double k[6] = {alpha, gamma, beta, alpha * u + gamma * v, beta * v + gamma * u,
                         alpha * u * u + beta * v * v + 2 * gamma * u * v};
    for (int a = 0; a < 6; ++a)
      for (int e = 0; e < 6; ++e) m[a][e] += k[a] * mono[e];
    const double rho1 = t.w1 * t.y1 - t.l * t.w2 * t.y2, rho2 = t.w2 * t.y2, rho3 = rho1 * u + rho2 * v;
    g[0] -= rho1 * x, g[1] -= rho1 * y, g[2] -= rho1;
    g[3] -= rho2 * x, g[4] -= rho2 * y, g[5] -= rho2;
    g[6] += rho3 * x, g[7] += rho3 * y;
  }
  void assemble(Eigen::Matrix<double, 8, 8>* J, Eigen::Matrix<double, 8, 1>* r) const {
    static const int T[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};  // p p^T (i, j) -> monomial
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        (*J)(i, j) = m[0][T[i][j]];
        (*J)(i, 3 + j) = (*J)(3 + j, i) = m[1][T[i][j]];
        (*J)(3 + i, 3 + j) = m[2][T[i][j]];
      }
      for (int j = 0; j < 2; ++j) {
        (*J)(i, 6 + j) = (*J)(6 + j, i) = -m[3][T[i][j]];
        (*J)(3 + i, 6 + j) = (*J)(6 + j, 3 + i) = -m[4][T[i][j]];
      }
    }
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) (*J)(6 + i, 6 + j) = m[5][T[i][j]];
    for (int k = 0; k < 8; ++k) (*r)(k) = g[k];
  }
};

}  // namespace

Eigen::VectorXd sampson_squared_errors(const Eigen::Matrix3d& H, const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst,
                               double src_scale, double dst_scale) {
  Eigen::VectorXd out(src.cols());
  for (Eigen::Index i = 0; i < src.cols(); ++i) {
    const SampsonTerms t = sampson_terms(H, src(0, i), src(1, i), dst(0, i), dst(1, i), src_scale, dst_scale);
    out(i) = t.ok ? t.error2() : INFINITY;
  }
  return out;
}

Eigen::Matrix3d refine_homography_sampson(const Eigen::Matrix3d& H0, const Eigen::Matrix2Xd& src,
                                          const Eigen::Matrix2Xd& dst, double src_scale, double dst_scale,
                                          int iterations) {
  using Mat8 = HomographyNormalMatrix;
  using Vec8 = HomographyNormalVector;
  // A pixel is `scale` units of the scaled frame: derivatives by a pixel are scale times larger.
  const double ks = src_scale, kd = dst_scale;
  Eigen::Matrix3d H = normalise_homography(H0);
  if (src.cols() < 4 || !H.allFinite()) return H0;
  auto linearise = [&](const Eigen::Matrix3d& h, Mat8* JtJ, Vec8* Jtr) -> double {
    double cost = 0;
    NormalSums sums;
    for (Eigen::Index i = 0; i < src.cols(); ++i) {
      const double x = src(0, i), y = src(1, i), u = dst(0, i), v = dst(1, i);
      const SampsonTerms t = sampson_terms(h, x, y, u, v, ks, kd);
      if (!t.ok) return INFINITY;
      cost += t.error2();
      if (JtJ) sums.add(t, x, y, u, v);
    }
    if (JtJ) sums.assemble(JtJ, Jtr);
    return cost;
  };
  // The cost is a sum of n squared errors of about cost / n each; a change of less than a
  // thousandth of one of them moves H by a few hundredths of its standard error at most. Near the
  // optimum each step gains about the square of the last one's share: a step that gained under 10
  // such units leaves less than one for the next. (From a least-squares start, Gauss-Newton is
  // within the noise after one step: the trials are scored without derivatives.)
  const double n = double(src.cols());
  const auto fitted =
      levenberg_marquardt_homography(H, linearise, [n](double c) { return 1e-3 * c / n; }, 10.0, iterations);
  return fitted ? *fitted : H0;
}

}  // namespace semtwin::geometry
