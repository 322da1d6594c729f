#include "geometry/point_checks.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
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
Eigen::Matrix<double, D, 1> sigmas(const Eigen::Matrix<double, D, Eigen::Dynamic>& p) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, D, D>> es;
  es.computeDirect(scatter<D>(p, nullptr), Eigen::EigenvaluesOnly);
  Eigen::Matrix<double, D, 1> ev = es.eigenvalues().reverse().cwiseMax(0.0).cwiseSqrt();
  return ev;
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
