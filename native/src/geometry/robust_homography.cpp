#include "geometry/robust_homography.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "geometry/homography.hpp"

namespace semtwin::geometry {

namespace {

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

// xorshift128+: fast, good enough for drawing samples, reproducible across platforms.
struct Rng {
  std::uint64_t a, b;
  explicit Rng(std::uint64_t seed) : a(seed ^ 0x9e3779b97f4a7c15ull), b(seed * 0xbf58476d1ce4e5b9ull + 1) {
    for (int i = 0; i < 8; ++i) next();
  }
  std::uint64_t next() {
    std::uint64_t x = a;
    const std::uint64_t y = b;
    a = y;
    x ^= x << 23;
    b = x ^ y ^ (x >> 17) ^ (y >> 26);
    return b + y;
  }
  int below(int n) { return int((next() >> 11) % std::uint64_t(n)); }
};

// A += a a^T + b b^T on the upper triangle (Eigen's rank updates are not inlined at this size);
// mirror() completes the lower triangle once the sums are done.
template <int D>
inline void add_outer2(Eigen::Matrix<double, D, D>* A, const Eigen::Matrix<double, D, 1>& a,
                       const Eigen::Matrix<double, D, 1>& b) {
  double* M = A->data();
  for (int c = 0; c < D; ++c)
    for (int r = 0; r <= c; ++r) M[c * D + r] += a[c] * a[r] + b[c] * b[r];
}
template <int D>
inline void mirror(Eigen::Matrix<double, D, D>* A) {
  for (int c = 0; c < D; ++c)
    for (int r = c + 1; r < D; ++r) (*A)(r, c) = (*A)(c, r);
}

inline Eigen::Matrix3d to_matrix(const Vec9& h) {
  Eigen::Matrix3d H;
  H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  return H;
}

inline double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

// Rejects a 4-sample that is degenerate or cannot come from an orientation-consistent homography.
bool sample_ok(const Eigen::Matrix2Xd& s, const Eigen::Matrix2Xd& d, const int idx[4]) {
  static const int tri[4][3] = {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}};
  int sign = 0;
  for (const auto& t : tri) {
    const Eigen::Vector2d s0 = s.col(idx[t[0]]), s1 = s.col(idx[t[1]]), s2 = s.col(idx[t[2]]);
    const Eigen::Vector2d d0 = d.col(idx[t[0]]), d1 = d.col(idx[t[1]]), d2 = d.col(idx[t[2]]);
    const double as = cross2(s0, s1, s2), ad = cross2(d0, d1, d2);
    // Area against the squared side lengths: ~0 means three nearly collinear points.
    const double ss = (s1 - s0).squaredNorm() + (s2 - s0).squaredNorm() + (s2 - s1).squaredNorm();
    const double sd = (d1 - d0).squaredNorm() + (d2 - d0).squaredNorm() + (d2 - d1).squaredNorm();
    if (std::abs(as) < 1e-3 * ss || std::abs(ad) < 1e-3 * sd) return false;
    const int sg = (as > 0) == (ad > 0) ? 1 : -1;
    if (sign == 0) sign = sg;
    else if (sg != sign) return false;
  }
  return true;
}

// Exact homography through 4 correspondences with h9 = 1 (normalised coordinates keep h9 away
// from 0 in practice; a singular system rejects the sample).
bool minimal_homography(const Eigen::Matrix2Xd& s, const Eigen::Matrix2Xd& d, const int idx[4], Eigen::Matrix3d* H) {
  Eigen::Matrix<double, 8, 8> A;
  Eigen::Matrix<double, 8, 1> b;
  for (int k = 0; k < 4; ++k) {
    const double x = s(0, idx[k]), y = s(1, idx[k]), u = d(0, idx[k]), v = d(1, idx[k]);
    A.row(2 * k) << x, y, 1, 0, 0, 0, -u * x, -u * y;
    A.row(2 * k + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
    b(2 * k) = u;
    b(2 * k + 1) = v;
  }
  Eigen::PartialPivLU<Eigen::Matrix<double, 8, 8>> lu(A);
  if (!(std::abs(lu.determinant()) > 1e-12)) return false;
  const Eigen::Matrix<double, 8, 1> h = lu.solve(b);
  if (!h.allFinite()) return false;
  *H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0;
  return true;
}

inline double transfer_sq(const Eigen::Matrix3d& H, const Eigen::Vector2d& x, const Eigen::Vector2d& y) {
  const double w = H(2, 0) * x.x() + H(2, 1) * x.y() + H(2, 2);
  if (!(w > 0)) return std::numeric_limits<double>::infinity();  // behind: cannot be an inlier
  const double u = (H(0, 0) * x.x() + H(0, 1) * x.y() + H(0, 2)) / w - y.x();
  const double v = (H(1, 0) * x.x() + H(1, 1) * x.y() + H(1, 2)) / w - y.y();
  return u * u + v * v;
}

// MSAC cost, stopping early once it exceeds `bail`.
double msac_cost(const Eigen::Matrix3d& H, const Eigen::Matrix2Xd& s, const Eigen::Matrix2Xd& d, double thr2,
                 double bail, int* inliers) {
  double cost = 0;
  int n_in = 0;
  for (Eigen::Index i = 0; i < s.cols(); ++i) {
    const double e2 = transfer_sq(H, s.col(i), d.col(i));
    if (e2 < thr2) {
      cost += e2;
      ++n_in;
    } else {
      cost += thr2;
    }
    if (cost > bail) return std::numeric_limits<double>::infinity();
  }
  *inliers = n_in;
  return cost;
}

// Least-squares DLT over the points with e^2 < thr2 under H (all given points if H is null):
// smallest eigenvector of sum A_i^T A_i. Returns false with fewer than 4 such points.
bool least_squares_dlt(const Eigen::Matrix2Xd& s, const Eigen::Matrix2Xd& d, const Eigen::Matrix3d* H, double thr2,
                       const std::vector<std::uint8_t>* mask, Eigen::Matrix3d* out) {
  Mat9 M = Mat9::Zero();
  int used = 0;
  Vec9 r1, r2;
  for (Eigen::Index i = 0; i < s.cols(); ++i) {
    if (mask && !(*mask)[i]) continue;
    if (H && !(transfer_sq(*H, s.col(i), d.col(i)) < thr2)) continue;
    const double x = s(0, i), y = s(1, i), u = d(0, i), v = d(1, i);
    r1 << x, y, 1, 0, 0, 0, -u * x, -u * y, -u;
    r2 << 0, 0, 0, x, y, 1, -v * x, -v * y, -v;
    add_outer2<9>(&M, r1, r2);
    ++used;
  }
  if (used < 4) return false;
  mirror<9>(&M);
  Eigen::SelfAdjointEigenSolver<Mat9> es(M);
  Eigen::Matrix3d Hn = to_matrix(es.eigenvectors().col(0));
  if (!Hn.allFinite()) return false;
  *out = normalise_homography(Hn);
  return out->allFinite();
}

void check_inputs(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst) {
  if (src.cols() != dst.cols()) throw InvalidInput("find_homography: src and dst must have the same number of points");
  if (src.cols() < 4)
    throw InvalidInput("find_homography: needs at least 4 correspondences, got " + std::to_string(src.cols()));
  if (!src.allFinite() || !dst.allFinite()) throw InvalidInput("find_homography: points must be finite");
}

}  // namespace

Eigen::Matrix3d refine_homography(const Eigen::Matrix3d& H0, const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst,
                                  int iterations) {
  check_inputs(src, dst);
  using Mat8 = Eigen::Matrix<double, 8, 8>;
  using Vec8 = Eigen::Matrix<double, 8, 1>;
  Eigen::Matrix3d H = normalise_homography(H0);
  auto linearise = [&](const Eigen::Matrix3d& h, Mat8* JtJ, Vec8* Jtr) {
    double cost = 0;
    if (JtJ) JtJ->setZero(), Jtr->setZero();
    Eigen::Matrix<double, 8, 1> ju, jv;
    for (Eigen::Index i = 0; i < src.cols(); ++i) {
      const double x = src(0, i), y = src(1, i);
      const double w = h(2, 0) * x + h(2, 1) * y + h(2, 2);
      const double u = (h(0, 0) * x + h(0, 1) * y + h(0, 2)) / w;
      const double v = (h(1, 0) * x + h(1, 1) * y + h(1, 2)) / w;
      const double ru = u - dst(0, i), rv = v - dst(1, i);
      cost += ru * ru + rv * rv;
      if (!JtJ) continue;
      const double iw = 1.0 / w;
      ju << x * iw, y * iw, iw, 0, 0, 0, -u * x * iw, -u * y * iw;
      jv << 0, 0, 0, x * iw, y * iw, iw, -v * x * iw, -v * y * iw;
      add_outer2<8>(JtJ, ju, jv);
      *Jtr += ju * ru + jv * rv;
    }
    if (JtJ) mirror<8>(JtJ);
    return cost;
  };
  Mat8 JtJ;
  Vec8 Jtr;
  double cost = linearise(H, &JtJ, &Jtr);
  double lambda = 1e-4;
  for (int it = 0; it < iterations; ++it) {
    Mat8 A = JtJ;
    A.diagonal() *= (1 + lambda);
    const Vec8 step = A.ldlt().solve(-Jtr);
    if (!step.allFinite()) break;
    Eigen::Matrix3d Hn = H;
    for (int k = 0; k < 8; ++k) Hn(k / 3, k % 3) += step(k);
    Mat8 JtJn;
    Vec8 Jtrn;
    const double cn = linearise(Hn, &JtJn, &Jtrn);
    if (cn < cost) {
      const double gain = cost - cn;
      H = Hn, JtJ = JtJn, Jtr = Jtrn, cost = cn;
      lambda = std::max(lambda * 0.1, 1e-10);
      if (gain < 1e-10 * (cost + 1e-300)) break;
    } else {
      lambda *= 10;
      if (lambda > 1e6) break;
    }
  }
  return H;
}

RobustHomography find_homography(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst,
                                 const RobustHomographyOptions& o) {
  check_inputs(src, dst);
  if (!(o.threshold_px > 0) || !std::isfinite(o.threshold_px))
    throw InvalidInput("find_homography: threshold_px must be positive");
  if (!(o.confidence > 0 && o.confidence < 1)) throw InvalidInput("find_homography: confidence must be in (0, 1)");
  if (o.max_iterations < 1) throw InvalidInput("find_homography: max_iters must be at least 1");

  const int n = int(src.cols());
  RobustHomography result;
  result.inliers.assign(n, 0);
  // Work in Hartley-normalised coordinates; the threshold scales with dst's normalisation.
  Eigen::Matrix3d Ts, Td;
  try {
    Ts = hartley_normalisation(src);
    Td = hartley_normalisation(dst);
  } catch (const InvalidInput&) {
    return result;  // all points coincide: no homography
  }
  const Eigen::Matrix2Xd s = (Ts.topLeftCorner<2, 2>() * src).colwise() + Ts.topRightCorner<2, 1>();
  const Eigen::Matrix2Xd d = (Td.topLeftCorner<2, 2>() * dst).colwise() + Td.topRightCorner<2, 1>();
  const double thr = o.threshold_px * Td(0, 0);
  const double thr2 = thr * thr;

  Rng rng(o.seed);
  Eigen::Matrix3d best_H;
  double best_cost = std::numeric_limits<double>::infinity();
  int best_inliers = 0;
  long needed = o.max_iterations;
  const double log_fail = std::log(1 - o.confidence);

  auto update_needed = [&]() {
    const double w = double(best_inliers) / n;
    const double p4 = w * w * w * w;
    if (p4 >= 1) needed = o.min_iterations;
    else if (p4 > 0) {
      const double k = log_fail / std::log1p(-p4);
      needed = std::clamp<long>(long(std::ceil(k)), o.min_iterations, o.max_iterations);
    }
  };

  auto local_optimise = [&](const Eigen::Matrix3d& H0) {
    // Iterative least squares with the threshold shrinking from 3t to t.
    Eigen::Matrix3d H = H0;
    for (double m : {3.0, 2.0, 1.5, 1.0, 1.0}) {
      Eigen::Matrix3d Hn;
      if (!least_squares_dlt(s, d, &H, thr2 * m * m, nullptr, &Hn)) break;
      H = Hn;
    }
    int inl = 0;
    const double c = msac_cost(H, s, d, thr2, best_cost, &inl);
    if (c < best_cost) best_cost = c, best_H = H, best_inliers = inl;
  };

  int it = 0;
  int lo_inliers = 0;
  for (; it < needed && it < o.max_iterations; ++it) {
    int idx[4];
    for (int k = 0; k < 4; ++k) {
      bool repeat;
      do {
        idx[k] = rng.below(n);
        repeat = false;
        for (int j = 0; j < k; ++j) repeat |= idx[j] == idx[k];
      } while (repeat);
    }
    if (!sample_ok(s, d, idx)) continue;
    Eigen::Matrix3d H;
    if (!minimal_homography(s, d, idx, &H)) continue;
    int inl = 0;
    const double c = msac_cost(H, s, d, thr2, best_cost, &inl);
    if (!(c < best_cost)) continue;
    best_cost = c, best_H = H, best_inliers = inl;
    // LO on a so-far-best model only when its support has grown by 10 % since the last LO: the
    // least-squares passes over all points are what costs, and small gains rarely change the answer.
    if (o.local_optimisation && inl >= 8 && inl > 1.1 * lo_inliers) {
      lo_inliers = inl;
      local_optimise(H);
    }
    update_needed();
  }
  result.iterations = it;
  if (best_inliers < 4) return result;

  // Final refit on the inliers: DLT, then LM on the transfer error, then re-selection.
  Eigen::Matrix3d H = best_H;
  std::vector<Eigen::Index> previous_inliers;
  for (int round = 0; round < 2; ++round) {
    Eigen::Matrix3d Hn;
    if (least_squares_dlt(s, d, &H, thr2, nullptr, &Hn)) {
      int a = 0, b = 0;
      if (msac_cost(Hn, s, d, thr2, std::numeric_limits<double>::infinity(), &a) <=
          msac_cost(H, s, d, thr2, std::numeric_limits<double>::infinity(), &b) * 1.5)
        H = Hn;
    }
    if (o.final_refinement) {
      std::vector<Eigen::Index> in;
      for (Eigen::Index i = 0; i < n; ++i)
        if (transfer_sq(H, s.col(i), d.col(i)) < thr2) in.push_back(i);
      if (in == previous_inliers) break;  // the set no longer changes: the refit is done
      if (in.size() >= 4) {
        Eigen::Matrix2Xd si(2, in.size()), di(2, in.size());
        for (std::size_t k = 0; k < in.size(); ++k) si.col(k) = s.col(in[k]), di.col(k) = d.col(in[k]);
        H = refine_homography(H, si, di, 10);
      }
      previous_inliers.swap(in);
    }
  }

  const Eigen::Matrix3d Hpx = normalise_homography(Td.inverse() * H * Ts);
  if (!Hpx.allFinite()) return result;
  double sum2 = 0;
  int n_in = 0;
  for (int i = 0; i < n; ++i) {
    const double e2 = transfer_sq(H, s.col(i), d.col(i));
    if (e2 < thr2) {
      result.inliers[i] = 1;
      ++n_in;
      sum2 += e2;
    }
  }
  if (n_in < 4) {
    result.inliers.assign(n, 0);
    return result;
  }
  result.found = true;
  result.H = Hpx;
  result.num_inliers = n_in;
  result.inlier_rms_px = std::sqrt(sum2 / n_in) / Td(0, 0);
  return result;
}

}  // namespace semtwin::geometry
