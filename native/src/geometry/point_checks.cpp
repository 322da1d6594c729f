#include "geometry/point_checks.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace semtwin::geometry {

bool all_finite(const Eigen::MatrixXd& points) { return points.allFinite(); }

namespace {

template <int D>
Eigen::Matrix<double, D, D> scatter(const Eigen::Matrix<double, D, Eigen::Dynamic>& p,
                                    Eigen::Matrix<double, D, 1>* mean_out) {
  const Eigen::Matrix<double, D, 1> mean = p.rowwise().mean();
  Eigen::Matrix<double, D, D> s = Eigen::Matrix<double, D, D>::Zero();
  for (Eigen::Index i = 0; i < p.cols(); ++i) {
    const Eigen::Matrix<double, D, 1> d = p.col(i) - mean;
    s.noalias() += d * d.transpose();
  }
  if (mean_out) *mean_out = mean;
  return s / std::max<double>(1.0, double(p.cols()));
}

template <int D>
Eigen::Matrix<double, D, 1> sigmas_of_scatter(const Eigen::Matrix<double, D, D>& s) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, D, D>> es;
  es.computeDirect(s, Eigen::EigenvaluesOnly);
  Eigen::Matrix<double, D, 1> ev = es.eigenvalues().reverse().cwiseMax(0.0).cwiseSqrt();
  return ev;
}

template <int D>
Eigen::Matrix<double, D, 1> sigmas(const Eigen::Matrix<double, D, Eigen::Dynamic>& p) {
  return sigmas_of_scatter<D>(scatter<D>(p, nullptr));
}

template <int D>
int repeated(const Eigen::Matrix<double, D, Eigen::Dynamic>& p, double rel_tol) {
  const Eigen::Index n = p.cols();
  if (n < 2) return 0;
  // Extent: the largest side of the bounding box (cheap, and within sqrt(N) of the largest sigma).
  const double extent = (p.rowwise().maxCoeff() - p.rowwise().minCoeff()).maxCoeff();
  const double tol = rel_tol * extent;
  // Sorted as (key, index) pairs, on the stack for the usual small sets, by a key that mixes the
  // coordinates with irrational weights: sorting by x alone, a grid's columns (equal x) would make
  // every point of a column a candidate for every other. Points within tol in every coordinate
  // have keys within tol times the sum of the weights.
  constexpr double kWeight[3] = {1.0, 0.7548776662466927, 0.5698402909980532};
  double key_tol = 0;
  for (int d = 0; d < D; ++d) key_tol += kWeight[d] * tol;
  key_tol *= 1 + 1e-12;
  using Key = std::pair<double, int>;
  constexpr Eigen::Index kStack = 128;
  Key stack[kStack];
  std::vector<Key> heap;
  Key* keys = stack;
  if (n > kStack) heap.resize(n), keys = heap.data();
  for (Eigen::Index i = 0; i < n; ++i) {
    double k = 0;
    for (int d = 0; d < D; ++d) k += kWeight[d] * p(d, i);
    keys[i] = {k, int(i)};
  }
  std::sort(keys, keys + n, [](const Key& a, const Key& b) { return a.first < b.first; });
  int count = 0;
  for (Eigen::Index a = 0; a < n; ++a) {
    // Only points within key_tol in the key can coincide; scan backwards over that window.
    for (Eigen::Index b = a - 1; b >= 0 && keys[a].first - keys[b].first <= key_tol; --b) {
      if ((p.col(keys[a].second) - p.col(keys[b].second)).template lpNorm<Eigen::Infinity>() <= tol) {
        ++count;
        break;
      }
    }
  }
  return count;
}

template <int D>
Spread spread_of(const Eigen::Matrix<double, D, Eigen::Dynamic>& p, double rel_tol) {
  if (p.cols() < 2) return Spread::point;
  const Eigen::Matrix<double, D, 1> s = sigmas<D>(p);
  if (!(s(0) > 0)) return Spread::point;
  if (s(1) < rel_tol * s(0)) return Spread::line;
  if (D == 2 || s(D - 1) < rel_tol * s(0)) return Spread::plane;
  return Spread::volume;
}

}  // namespace

int count_repeated(const Eigen::Matrix2Xd& p, double rel_tol) { return repeated<2>(p, rel_tol); }
int count_repeated(const Eigen::Matrix3Xd& p, double rel_tol) { return repeated<3>(p, rel_tol); }
Spread spread(const Eigen::Matrix2Xd& p, double rel_tol) { return spread_of<2>(p, rel_tol); }
Spread spread(const Eigen::Matrix3Xd& p, double rel_tol) { return spread_of<3>(p, rel_tol); }

void principal_sigmas(const Eigen::Matrix3Xd& p, Eigen::Vector3d* sigma) {
  *sigma = p.cols() < 2 ? Eigen::Vector3d::Zero() : sigmas<3>(p);
}

void collinear_coplanar(const Eigen::Matrix3Xd& p, double line_tol, double plane_tol, bool* collinear,
                        bool* coplanar) {
  if (p.cols() < 2) {
    *collinear = !(0.0 >= line_tol * 0.0);
    *coplanar = 0.0 < plane_tol * 0.0;
    return;
  }
  const Eigen::Matrix3d C = scatter<3>(p, nullptr);
  // With eigenvalues l0 >= l1 >= l2 >= 0 (s_k^2): t = l0 + l1 + l2, q = l0 l1 + l0 l2 + l1 l2,
  // d = l0 l1 l2. Since l0 l1 <= q <= 3 l0 l1 and t / 3 <= l0 <= t:
  //   q / (3 t^2) <= l1 / l0 <= 9 q / t^2   and   d / (q t) <= l2 / l0 <= 9 d / (q t).
  // eq and ed bound the rounding of q and d (entries of a PSD matrix are at most t in size).
  const double t = C.trace();
  const double q = C(0, 0) * C(1, 1) - C(0, 1) * C(0, 1) + C(0, 0) * C(2, 2) - C(0, 2) * C(0, 2) +
                   C(1, 1) * C(2, 2) - C(1, 2) * C(1, 2);
  const double d = C.determinant();
  const double a2 = line_tol * line_tol, b2 = plane_tol * plane_tol;
  const double eq = 1e-13 * t * t, ed = 1e-13 * t * t * t;
  bool col_known = false, cop_known = false;
  if (std::isfinite(t) && t > 0 && std::isfinite(q) && std::isfinite(d) && a2 >= 1e-10 && b2 >= 1e-10) {
    if (q - eq >= 6 * a2 * t * t) {  // l1 / l0 >= 2 a^2
      *collinear = false, col_known = true;
      if (9 * (d + ed) <= 0.5 * b2 * t * (q - eq)) *coplanar = true, cop_known = true;  // l2 / l0 <= b^2 / 2
      else if (d - ed >= 2 * b2 * t * (q + eq)) *coplanar = false, cop_known = true;     // l2 / l0 >= 2 b^2
    }
  }
  if (col_known && cop_known) return;
  const Eigen::Vector3d s = sigmas_of_scatter<3>(C);
  *collinear = !(s(1) >= line_tol * s(0));
  *coplanar = s(2) < plane_tol * s(0);
}

Eigen::Matrix3d principal_axes(const Eigen::Matrix3Xd& p, Eigen::Vector3d* sigma, Eigen::Vector3d* centroid) {
  Eigen::Vector3d mean;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(scatter<3>(p, &mean));
  Eigen::Matrix3d axes = es.eigenvectors().rowwise().reverse();
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  if (sigma) *sigma = es.eigenvalues().reverse().cwiseMax(0.0).cwiseSqrt();
  if (centroid) *centroid = mean;
  return axes;
}

}  // namespace semtwin::geometry
