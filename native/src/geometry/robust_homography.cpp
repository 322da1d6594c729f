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
#include "geometry/homography_levenberg_marquardt.hpp"
#include "geometry/match_frames.hpp"
#include "geometry/sampson_refinement.hpp"

namespace semtwin::geometry {

namespace {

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

// Exact homography through 4 correspondences, by projective bases: with A = [p1 p2 p3] (points
// as homogeneous columns) and A l = p4, the matrix A diag(l) takes e1, e2, e3 and (1, 1, 1) to the
// four points, so H = Ad diag(ld / ls) As^-1 takes src to dst. Two 3 x 3 inverses instead of an
// 8 x 8 LU. False for a singular configuration or H(2,2) ~ 0 (which normalised coordinates keep
// away in practice).
bool minimal_homography(const Eigen::Matrix2Xd& s, const Eigen::Matrix2Xd& d, const int idx[4], Eigen::Matrix3d* H) {
  auto frame = [&](const Eigen::Matrix2Xd& p, Eigen::Matrix3d* A, Eigen::Matrix3d* Ainv, Eigen::Vector3d* l) {
    *A << p(0, idx[0]), p(0, idx[1]), p(0, idx[2]), p(1, idx[0]), p(1, idx[1]), p(1, idx[2]), 1, 1, 1;
    bool ok = false;
    double det = 0;
    A->computeInverseAndDetWithCheck(*Ainv, det, ok, 1e-12);
    if (!ok) return false;
    *l = *Ainv * Eigen::Vector3d(p(0, idx[3]), p(1, idx[3]), 1);
    return l->allFinite() && l->cwiseAbs().minCoeff() > 1e-12;
  };
  Eigen::Matrix3d As, Asi, Ad, Adi;
  Eigen::Vector3d ls, ld;
  if (!frame(s, &As, &Asi, &ls) || !frame(d, &Ad, &Adi, &ld)) return false;
  const Eigen::Vector3d r = ld.cwiseQuotient(ls);
  const Eigen::Matrix3d Hn = Ad * r.asDiagonal() * Asi;
  if (!Hn.allFinite() || !(std::abs(Hn(2, 2)) > 1e-12 * Hn.norm())) return false;
  *H = Hn / Hn(2, 2);
  return true;
}

inline double transfer_sq(const Eigen::Matrix3d& H, const Eigen::Vector2d& x, const Eigen::Vector2d& y) {
  const double w = H(2, 0) * x.x() + H(2, 1) * x.y() + H(2, 2);
  if (!(w > 0)) return std::numeric_limits<double>::infinity();  // behind: cannot be an inlier
  const double u = (H(0, 0) * x.x() + H(0, 1) * x.y() + H(0, 2)) / w - y.x();
  const double v = (H(1, 0) * x.x() + H(1, 1) * x.y() + H(1, 2)) / w - y.y();
  return u * u + v * v;
}

// The MSAC cost averaged over every threshold s in (0, t]: each point costs
//   (1/t) int_0^t min(e^2 / s^2, 1) ds = 1 - (1 - e/t)^2  for e < t, and 1 beyond,
// the truncated quadratic marginalised over the noise scale (in the spirit of MAGSAC's
// sigma-consensus). Unlike MSAC at t alone it ranks models by how many matches they fit closely,
// not only within t: a model bent to take in a second, nearby structure of matches (a few px off)
// collects more matches within t but fits fewer of them tightly, and scores worse. Stops early
// once the cost exceeds `bail`; *inliers counts e < t, *tight e < t / 2.
// The correspondences split into coordinate arrays, so that the scoring loop vectorises.
// The matches go in the order `order` gives (a random one, so that a test on the first matches
// sees a fair sample of them even when the caller sorted them, e.g. by descriptor distance).
// With the matches' feature frames (f not empty), a match whose frame disagrees with the model
// (match_frames.hpp) is an outlier whatever its transfer error.
struct Columns {
  std::vector<double> x, y, u, v;
  FrameColumns f;
  Columns(const Eigen::Matrix2Xd& s, const Eigen::Matrix2Xd& d, const std::vector<int>& order, FrameColumns frames)
      : x(s.cols()), y(s.cols()), u(s.cols()), v(s.cols()), f(std::move(frames)) {
    for (Eigen::Index k = 0; k < s.cols(); ++k) {
      const int i = order[k];
      x[k] = s(0, i), y[k] = s(1, i), u[k] = d(0, i), v[k] = d(1, i);
    }
  }
};

// Sequential probability ratio test on the matches within t (Matas & Chum, "Randomized RANSAC
// with Sequential Probability Ratio Test", 2005): a model is "good" if a match is within t with
// probability eps (the best model's inlier ratio so far), "bad" if with probability delta (what
// rejected models show). The likelihood ratio bad : good grows by delta / eps for a match within
// t and by (1 - delta) / (1 - eps) for one beyond; the model is rejected once its logarithm
// exceeds log_a. A good model is then rejected with probability at most 1 / A.
struct Sprt {
  bool on = false;
  double log_in = 0, log_out = 0, log_a = 0;
};

// What a scoring pass saw: matches within t, within t / sqrt 2, and how many were looked at.
struct Score {
  double cost = std::numeric_limits<double>::infinity();
  int inliers = 0, tight = 0, seen = 0;
  bool rejected = false;  // stopped by the bail-out or the SPRT
  bool rejected_by_frames = false;  // passed on points, stopped once the frames were counted
};

// kStore: each match's squared error (thr2 for one behind the camera) goes to e2_out[k], in the
// columns' order, for the local optimisation's next least-squares step.
template <bool kStore>
Score msac_score_impl(const Eigen::Matrix3d& H, const Columns& P, double thr2, double bail, const Sprt& sprt,
                      double* e2_out) {
  const double thr = std::sqrt(thr2), inv_thr = 1.0 / thr, tight2 = 0.5 * thr2;
  const double h0 = H(0, 0), h1 = H(0, 1), h2 = H(0, 2), h3 = H(1, 0), h4 = H(1, 1), h5 = H(1, 2), h6 = H(2, 0),
               h7 = H(2, 1), h8 = H(2, 2);
  const double *X = P.x.data(), *Y = P.y.data(), *U = P.u.data(), *V = P.v.data();
  const Eigen::Index n = Eigen::Index(P.x.size());
  Score s;
  double cost = 0, llr = 0;
  int n_in = 0, n_tight = 0;
  // Branch-free blocks (the compiler vectorises them); the tests are made once per block.
  constexpr Eigen::Index kBlock = 16;
  for (Eigen::Index i0 = 0; i0 < n; i0 += kBlock) {
    const Eigen::Index i1 = std::min(n, i0 + kBlock);
    double block = 0;
    int in_b = 0, tight_b = 0;
    for (Eigen::Index i = i0; i < i1; ++i) {
      const double x = X[i], y = Y[i];
      const double w = h6 * x + h7 * y + h8;
      const double iw = 1.0 / w;
      const double u = (h0 * x + h1 * y + h2) * iw - U[i], v = (h3 * x + h4 * y + h5) * iw - V[i];
      // Behind the camera (w <= 0) or not finite: an outlier.
      const double e2 = w > 0 ? u * u + v * v : thr2;
      if constexpr (kStore) e2_out[i] = e2;
      const double e2c = e2 < thr2 ? e2 : thr2;
      const double q = 1 - std::sqrt(e2c) * inv_thr;
      block += 1 - q * q;
      in_b += e2 < thr2;
      tight_b += e2 < tight2;
    }
    cost += block;
    n_in += in_b;
    n_tight += tight_b;
    s.seen = int(i1);
    s.inliers = n_in;
    if (cost > bail) {
      s.rejected = true;
      return s;
    }
    if (sprt.on) {
      llr += in_b * sprt.log_in + double(i1 - i0 - in_b) * sprt.log_out;
      if (llr > sprt.log_a) {
        s.rejected = true;
        return s;
      }
    }
  }
  s.cost = cost;
  s.tight = n_tight;
  return s;
}

Score msac_score(const Eigen::Matrix3d& H, const Columns& P, double thr2, double bail, const Sprt& sprt = {}) {
  return msac_score_impl<false>(H, P, thr2, bail, sprt, nullptr);
}

// With frames: the score `s` of H from its points' pass (e2: each match's squared error there, in
// the columns' order) with each match within t whose frame disagrees with H made an outlier, its
// cost 1 - (1 - e/t)^2 raised to 1. The frames can only add outliers, so that a model the points'
// pass rejects needs no frames' pass; and only the matches within t are looked at. (The test in
// the scoring pass itself, for every match, cost 1.6-1.8x the time per call.)
Score with_frames(const Eigen::Matrix3d& H, const Columns& P, const double* e2, double thr2, double bail, Score s,
                  std::vector<double>* scratch) {
  const double h[9] = {H(0, 0), H(0, 1), H(0, 2), H(1, 0), H(1, 1), H(1, 2), H(2, 0), H(2, 1), H(2, 2)};
  const double det_h = H.determinant(), inv_thr = 1 / std::sqrt(thr2), tight2 = 0.5 * thr2;
  const std::size_t n = P.x.size();
  double* bad = scratch->data();  // 1 or 0 (doubles, so that the loop vectorises)
  const double *X = P.x.data(), *Y = P.y.data(), *C1 = P.f.c1.data(), *S1 = P.f.s1.data(), *C2 = P.f.c2.data(),
               *S2 = P.f.s2.data(), *R2 = P.f.r2.data();
  const double cos2_tol = P.f.cos2_tol, k2 = P.f.k2;
  // Branch-free (it vectorises): which matches within t disagree; then their costs, one by one.
  for (std::size_t i = 0; i < n; ++i) {
    const double x = X[i], y = Y[i];
    const double iw = 1 / (h[6] * x + h[7] * y + h[8]);
    const double px = (h[0] * x + h[1] * y + h[2]) * iw, py = (h[3] * x + h[4] * y + h[5]) * iw;
    const bool agrees = frame_agrees(h, det_h, px, py, iw, C1[i], S1[i], C2[i], S2[i], R2[i], cos2_tol, k2);
    bad[i] = ((e2[i] < thr2) & !agrees) ? 1.0 : 0.0;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!bad[i]) continue;
    const double q = 1 - std::sqrt(e2[i]) * inv_thr;
    s.cost += q * q;
    s.inliers -= 1;
    s.tight -= e2[i] < tight2;
  }
  s.rejected = !(s.cost <= bail);
  return s;
}

double msac_cost(const Eigen::Matrix3d& H, const Columns& P, double thr2, double bail, int* inliers,
                 int* tight = nullptr) {
  const Score s = msac_score(H, P, thr2, bail);
  if (s.rejected) return std::numeric_limits<double>::infinity();
  *inliers = s.inliers;
  if (tight) *tight = s.tight;
  return s.cost;
}

// The DLT normal matrix sum_i k_i^2 (a_i a_i^T + b_i b_i^T) of the rows
//   a = (p, 0, -u p), b = (0, p, -v p),  p = (x, y, 1),
// has the block form [P 0 -U; 0 P -V; -U -V W] with P = sum k^2 p p^T, U = sum k^2 u p p^T,
// V = sum k^2 v p p^T, W = sum k^2 (u^2 + v^2) p p^T: four symmetric 3 x 3 sums (24 numbers)
// instead of the 45 entries of the 9 x 9 upper triangle.
struct DltSums {
  double m[4][6] = {};  // P, U, V, W; entries xx xy x yy y 1
  int used = 0;
  void add(double k2, double x, double y, double u, double v) {
    const double pp[6] = {x * x, x * y, x, y * y, y, 1};
    const double f[4] = {k2, k2 * u, k2 * v, k2 * (u * u + v * v)};
    for (int a = 0; a < 4; ++a)
      for (int e = 0; e < 6; ++e) m[a][e] += f[a] * pp[e];
    ++used;
  }
  // The minimum of h^T M h over the homographies with |h3| = 1 (h1, h2, h3 the rows of H; the
  // third row is what turns the algebraic residual into the transfer error, so it is the natural
  // scale to fix). For a given h3 the cost is minimal at h1 = P^-1 U h3, h2 = P^-1 V h3, which
  // leaves h3^T (W - U P^-1 U - V P^-1 V) h3: h3 is the smallest eigenvector of that 3 x 3 matrix.
  // (The 9 x 9 eigenproblem under |h| = 1 took most of the local optimisation's time.)
  bool solve(Eigen::Matrix3d* out) const {
    auto sym = [](const double* q) {
      Eigen::Matrix3d b;
      b << q[0], q[1], q[2], q[1], q[3], q[4], q[2], q[4], q[5];
      return b;
    };
    const Eigen::Matrix3d P = sym(m[0]), U = sym(m[1]), V = sym(m[2]), W = sym(m[3]);
    const Eigen::LLT<Eigen::Matrix3d> llt(P);
    if (llt.info() != Eigen::Success) return false;
    const Eigen::Matrix3d PiU = llt.solve(U), PiV = llt.solve(V);
    Eigen::Matrix3d S = W - U * PiU - V * PiV;
    S = 0.5 * (S + S.transpose()).eval();
    if (!S.allFinite()) return false;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(S);
    const Eigen::Vector3d h3 = es.eigenvectors().col(0);
    Eigen::Matrix3d Hn;
    Hn.row(0) = (PiU * h3).transpose();
    Hn.row(1) = (PiV * h3).transpose();
    Hn.row(2) = h3.transpose();
    if (!Hn.allFinite()) return false;
    *out = normalise_homography(Hn);
    return out->allFinite();
  }
};

// Least-squares DLT over the points with e^2 < thr2 under H (all given points if H is null):
// smallest eigenvector of sum A_i^T A_i. Returns false with fewer than 4 such points.
bool least_squares_dlt(const Eigen::Matrix2Xd& s, const Eigen::Matrix2Xd& d, const Eigen::Matrix3d* H, double thr2,
                       Eigen::Matrix3d* out) {
  DltSums sums;
  for (Eigen::Index i = 0; i < s.cols(); ++i) {
    if (H && !(transfer_sq(*H, s.col(i), d.col(i)) < thr2)) continue;
    sums.add(1.0, s(0, i), s(1, i), d(0, i), d(1, i));
  }
  return sums.used >= 4 && sums.solve(out);
}

// One iteratively re-weighted least-squares step on the cost msac_cost scores: the DLT rows of each
// point with e < t under H are weighted by that loss's IRLS weight, rho'(e) / 2e ~ t / e - 1 (e
// floored at t / 20), and by 1 / w^2 with w = H's third row applied to the point, which turns the
// algebraic residual into the transfer error. Points at or beyond t get no weight, so the step
// cannot reach out to matches the score counts as outliers. False with fewer than 8 such points.
// The matches' squared errors e2 under H come from the scoring pass (msac_score_impl<true>), in
// the columns' order.
bool reweighted_dlt(const Columns& P, const std::vector<double>& e2, const Eigen::Matrix3d& H, double thr2,
                    Eigen::Matrix3d* out) {
  const double thr = std::sqrt(thr2), e_min = 0.05 * thr;
  DltSums sums;
  for (std::size_t k = 0; k < e2.size(); ++k) {
    if (!(e2[k] < thr2)) continue;
    const double x = P.x[k], y = P.y[k];
    const double w = H(2, 0) * x + H(2, 1) * y + H(2, 2);
    const double e = std::max(std::sqrt(e2[k]), e_min);
    const double k2 = (thr / e - 1) / (w * w);
    if (!(k2 > 0)) continue;
    sums.add(k2, x, y, P.u[k], P.v[k]);
  }
  return sums.used >= 8 && sums.solve(out);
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
  using Mat8 = HomographyNormalMatrix;
  using Vec8 = HomographyNormalVector;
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
  // A step predicted to gain under 1e-8 of the cost leaves the fit within a few thousandths of its
  // standard error of the optimum: not worth a pass over the points.
  const auto fitted =
      levenberg_marquardt_homography(H, linearise, [](double c) { return 1e-8 * (c + 1e-300); }, 1.0, iterations);
  return fitted ? *fitted : H;
}

namespace {

void check_options(const RobustHomographyOptions& o) {
  if (!(o.threshold_px > 0) || !std::isfinite(o.threshold_px))
    throw InvalidInput("find_homography: threshold_px must be positive");
  if (!(o.confidence > 0 && o.confidence < 1)) throw InvalidInput("find_homography: confidence must be in (0, 1)");
  if (o.max_iterations < 1) throw InvalidInput("find_homography: max_iters must be at least 1");
  if (!(o.lo_margin >= 0) || !std::isfinite(o.lo_margin)) throw InvalidInput("find_homography: lo_margin must be >= 0");
}

// A model and what its scoring pass saw.
struct Hypothesis {
  Eigen::Matrix3d H;
  double cost = std::numeric_limits<double>::infinity();
  int inliers = 0, tight = 0;
  bool sample = false;  // a minimal sample's model, its own four matches counted as outliers
};

// The randomised search: minimal samples, scored, the promising ones locally optimised, until the
// adaptive count is reached. Works on Hartley-normalised points (s, d) with the squared threshold
// thr2 in those units.
class SampleSearch {
 public:
  // frames: the matches' frames (null without), for frames scaled by ks (src) and kd (dst) units
  // per pixel.
  SampleSearch(const Eigen::Matrix2Xd& s, const Eigen::Matrix2Xd& d, double thr2, const RobustHomographyOptions& o,
               const MatchFrames* frames, double ks, double kd)
      : s_(s), d_(d), thr2_(thr2), o_(o), n_(int(s.cols())), rng_(o.seed), order_(shuffled(n_, &rng_)),
        source_frames_(frames), ks_(ks), kd_(kd), cols_(s, d, order_, FrameColumns{}),
        needed_(o.max_iterations), log_fail_(std::log(1 - o.confidence)) {}

  // The best model found (cost infinite if none) and the number of models scored. Only samples
  // that pass the checks and give a homography count: on pairs with few good matches most random
  // samples fail the oriented check, and counting those spent the budget on nothing (Oxford graf
  // 2->5, SIFT: the true homography found in 13 of 40 orders of the matches, 27 when counting
  // models). Draws stop at kDrawsPerModel times the budget, for inputs where nearly no sample passes
  // (kFramedDrawsPerModel once the frames are on, their own test refusing most samples: Oxford
  // graf 1->5, SIFT, the true H within 12 px for 30 / 37 / 40 of 40 seeds at 10 / 20 / 40, at
  // 4.3 / 8.6 / 17.7 ms a call).
  Hypothesis run(int* iterations) {
    int models = 0;
    for (long draws = 0; models < needed_ && models < o_.max_iterations &&
                         draws < (cols_.f.empty() ? kDrawsPerModel : kFramedDrawsPerModel) * long(o_.max_iterations);
         ++draws) {
      if (!try_sample()) continue;
      if (++models == o_.min_iterations && source_frames_ && hard()) use_frames();
    }
    *iterations = models;
    return best_;
  }
  const Columns& columns() const { return cols_; }  // the matches in the search's random order

 private:
  static std::vector<int> shuffled(int n, Rng* rng) {
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = i;
    for (int i = n - 1; i > 0; --i) std::swap(order[i], order[rng->below(i + 1)]);
    return order;
  }

  void draw(int idx[4]) {
    for (int k = 0; k < 4; ++k) {
      bool repeat;
      do {
        idx[k] = rng_.below(n_);
        repeat = false;
        for (int j = 0; j < k; ++j) repeat |= idx[j] == idx[k];
      } while (repeat);
    }
  }

  // Few of the matches fit the best model closely: a random sample is all inliers with probability
  // w^4 below kHardBelow, and the point-only score cannot be trusted to tell the plane's model from
  // wrong ones either (Oxford graf 1->5, SURF: 12 of 123 matches within 3 px of the true H).
  bool hard() const {
    const double w = double(best_.tight) / n_;
    return w * w * w * w < kHardBelow;
  }

  // With the matches' frames, once the first min_iterations models show the pair to be hard: from
  // then on samples are drawn guided while it stays hard and checked against their own frames,
  // and models are scored with the frames (the best so far scored again). Where the points find a
  // good model at once the frames are not used: the same results and time as without them (the
  // frames' test, its set-up and guided samples cost 1.3-1.4x the time per call there, for no gain
  // on the Oxford pairs).
  void use_frames() {
    frames_ = frame_columns(*source_frames_, ks_, kd_, o_.frame_angle_tolerance_deg, o_.frame_scale_tolerance);
    cols_.f = reordered(frames_, order_);
    similarities_ = match_similarities(frames_, o_.sample_angle_tolerance_deg, o_.sample_scale_tolerance);
    auto framed = [&](const Eigen::Matrix3d& H) {
      const Score points =
          msac_score_impl<true>(H, cols_, thr2_, std::numeric_limits<double>::infinity(), {}, e2_.data());
      return with_frames(H, cols_, e2_.data(), thr2_, std::numeric_limits<double>::infinity(), points, &bad_);
    };
    if (std::isfinite(best_.cost)) {
      const Score b = framed(best_.H);
      best_ = {best_.H, b.cost + (best_.sample ? kSampleSize : 0), b.inliers, b.tight, best_.sample};
    }
    if (std::isfinite(best_sample_cost_)) {
      const Score b = framed(best_sample_H_);
      best_sample_cost_ = b.cost + kSampleSize, best_sample_inliers_ = b.inliers;
    }
    update_needed();
    update_sprt();
  }

  // Guided draws while the pair stays hard: where random samples find an all-inlier sample within
  // a few hundred draws they do as well (guided draws pick matches of similar rotation and scale,
  // often close together, and their models went to local optimisation more often).
  bool guided() const { return !similarities_.empty() && hard(); }

  // With frames: the first match at random, the other three among the matches whose similarity
  // agrees with its own: drawn from those of about the same turn (a window of the matches sorted
  // by it), kept if the scale agrees too, kGuidedTries draws a match at most (false if one finds
  // none). Where few matches are on the plane this raises the chance of an all-inlier sample by
  // far: Oxford graf 1->5, SURF: 12 of 123 matches, (12/123)^4 = 1e-4 at random.
  bool draw_guided(int idx[4]) {
    idx[0] = rng_.below(n_);
    int first = 0, count = 0;
    similarities_.turn_window(idx[0], &first, &count);
    if (count < 4) return false;
    for (int k = 1; k < 4; ++k) {
      for (int tries = 0;; ++tries) {
        if (tries == kGuidedTries) return false;
        idx[k] = similarities_.by_turn[(first + rng_.below(count)) % n_];
        bool repeat = false;
        for (int j = 0; j < k; ++j) repeat |= idx[j] == idx[k];
        if (!repeat && similarities_.agree(idx[0], idx[k])) break;
      }
    }
    return true;
  }

  // Draws a sample and scores its model; false if the sample gave none.
  bool try_sample() {
    int idx[4];
    if (!guided()) draw(idx);
    else if (!draw_guided(idx)) return false;
    if (!sample_ok(s_, d_, idx)) return false;
    Eigen::Matrix3d H;
    if (!minimal_homography(s_, d_, idx, &H)) return false;
    if (!cols_.f.empty() && !sample_frames_agree(H, idx)) return false;
    // Samples compete with the best *sample* so far, not with the locally optimised best: a sample
    // model rarely scores as well as an optimised one, so that rule would leave LO to the first
    // good samples only, and the search to whichever basin they fell in.
    // A sample within lo_margin of the best sample's cost is optimised too: raw 4-point models
    // are noisy, and on graf 1->3 the samples near the true homography often score a few per
    // cent worse than the best sample of the bent basin, which then went unchallenged.
    // With frames the samples that reach scoring have passed their own frames' test, fewer are
    // junk, and more come within lo_margin of the best (Oxford graf 1->4 with SURF: 2.8x as many
    // local optimisations over 10 seeds, 3.3x on boat 1->6): a margin of its own.
    const double lo_bound = best_sample_cost_ * (1 + (cols_.f.empty() ? o_.lo_margin : o_.frame_lo_margin));
    // The sample's own four matches fit its model exactly by construction: they are no evidence
    // for it, and are scored as outliers (cost 1 each instead of 0). Otherwise, where few matches
    // are good, four wrong matches that fit each other beat the true model's dozen loose ones
    // (Oxford graf 1->5, SURF: 118.1 against 120.6).
    Score sc = score_sample(H, lo_bound - kSampleSize);
    if (sc.rejected_by_frames) return true;
    if (sc.rejected) {
      delta_sum_ += double(sc.inliers) / sc.seen;
      delta_models_ += 1;
      update_sprt();
      return true;
    }
    sc.cost += kSampleSize;
    if (!(sc.cost < lo_bound)) return true;
    if (sc.cost < best_sample_cost_) best_sample_cost_ = sc.cost, best_sample_inliers_ = sc.inliers, best_sample_H_ = H;
    const bool same_basin = agrees_with_best(H);  // with the best before this sample
    if (sc.cost < best_.cost) best_ = {H, sc.cost, sc.inliers, sc.tight, true};
    if (o_.local_optimisation && sc.inliers >= 8 && !same_basin) local_optimise({H, sc.cost, sc.inliers, sc.tight, true});
    update_needed();
    update_sprt();
    return true;
  }

  // The sample's score, first on the points alone (the frames can only add outliers, so that a
  // model the bail-out or the SPRT rejects on points would be rejected with frames too), then,
  // for the models that pass, with the frames. A model the frames reject is not taken as a bad
  // model for the SPRT's delta (which is learnt on points).
  Score score_sample(const Eigen::Matrix3d& H, double bail) {
    if (cols_.f.empty()) return msac_score_impl<false>(H, cols_, thr2_, bail, sprt_, nullptr);
    const Score points = msac_score_impl<true>(H, cols_, thr2_, bail, sprt_, e2_.data());
    if (points.rejected) return points;
    Score framed = with_frames(H, cols_, e2_.data(), thr2_, bail, points, &bad_);
    framed.rejected_by_frames = framed.rejected;
    return framed;
  }

  // With frames: the model must agree with its own four matches' frames (which it fits exactly in
  // position, so that they are the first test of it, and free).
  bool sample_frames_agree(const Eigen::Matrix3d& H, const int idx[4]) const {
    const double det_h = H.determinant();
    for (int k = 0; k < 4; ++k)
      if (!frame_agrees(H, det_h, s_(0, idx[k]), s_(1, idx[k]), frames_, std::size_t(idx[k]))) return false;
    return true;
  }

  // A sample model that maps each corner of the source points' bounding box to within t of where
  // the best model maps it is in the best model's basin: its local optimisation would end where
  // the best's did, and is skipped. (Local optimisation was about half the time per call; within
  // t/2 it is skipped less often, within 2t it loses accuracy: SURF median 0.334 -> 0.361 px.)
  bool agrees_with_best(const Eigen::Matrix3d& H) const {
    if (!std::isfinite(best_.cost)) return false;
    const double lim2 = thr2_;
    for (const Eigen::Vector2d& c : corners_) {
      const Eigen::Vector3d a = H * c.homogeneous(), b = best_.H * c.homogeneous();
      if (!(a.z() > 0 && b.z() > 0)) return false;
      if (!((a.hnormalized() - b.hnormalized()).squaredNorm() < lim2)) return false;
    }
    return true;
  }
  static std::vector<Eigen::Vector2d> box_corners(const Eigen::Matrix2Xd& s) {
    const Eigen::Vector2d lo = s.rowwise().minCoeff(), hi = s.rowwise().maxCoeff();
    return {lo, {hi.x(), lo.y()}, {lo.x(), hi.y()}, hi};
  }

  // The iteration count: enough samples to draw, with the given confidence, one whose 4 matches
  // all lie within t / 2 of the best model. The usual rule (all 4 within t) is too optimistic on
  // real matches, whose errors spread up to t: on Oxford graf 1->3 it stopped after 28-42 samples,
  // before any sample had led local optimisation into the true homography's basin (45 and more).
  // SPRT: a good sample survives the test with probability 1 - 1 / A, which the count allows for.
  void update_needed() {
    const double w = double(best_.tight) / n_;
    const double p4 = w * w * w * w * (o_.early_rejection ? 1 - 1 / kSprtA : 1.0);
    if (p4 >= 1) needed_ = o_.min_iterations;
    else if (p4 > 0) {
      const double k = log_fail_ / std::log1p(-p4);
      needed_ = std::clamp<long>(long(std::ceil(k)), o_.min_iterations, o_.max_iterations);
    }
  }

  // delta: the fraction of matches within t of a rejected model, a running mean over them from
  // a prior of 1 % (weight of 4 models), floored at 0.1 %; eps: the inlier ratio of the best
  // sample (not of the locally optimised best, which a raw sample model seldom reaches: the test
  // would then reject samples that beat the best sample).
  void update_sprt() {
    const double eps = double(best_sample_inliers_) / n_;
    const double delta = std::max(1e-3, delta_sum_ / delta_models_);
    sprt_.on = o_.early_rejection && eps > 0 && eps < 1 && delta < 0.5 * eps;
    if (!sprt_.on) return;
    sprt_.log_in = std::log(delta / eps);
    sprt_.log_out = std::log((1 - delta) / (1 - eps));
    sprt_.log_a = std::log(kSprtA);
  }

  // Local optimisation of the score itself: re-weighted least squares from the sample's model,
  // each step kept only while the score falls. (Plain least squares over everything within 3t,
  // shrinking to t, as in LO-RANSAC, reaches matches the score rejects: on Oxford graf 1->3 it
  // bends the model to take in a second group of matches 4-8 px off the true homography.)
  // Each step's errors come from the scoring pass of the model before it (one pass over the
  // matches a step, not two).
  // With frames the steps are taken on the points' score (on Oxford graf 1->5 and boat 1->6 the
  // same answers over 40 seeds as with the frames in every step, at a fraction of the cost), and
  // the model they reach is then scored with the frames; an unmoved sample is already scored.
  void local_optimise(Hypothesis h) {
    const bool framed = !cols_.f.empty();
    h.inliers = 0;
    const Score start =
        msac_score_impl<true>(h.H, cols_, thr2_, std::numeric_limits<double>::infinity(), {}, e2_.data());
    if (framed) h.cost = start.cost + kSampleSize;  // the sample's points' cost, its own four as outliers
    bool moved = false;
    for (int pass = 0; pass < 3; ++pass) {
      Eigen::Matrix3d Hn;
      if (!reweighted_dlt(cols_, e2_, h.H, thr2_, &Hn)) break;
      const Score sc = msac_score_impl<true>(Hn, cols_, thr2_, h.cost, {}, e2_next_.data());
      if (sc.rejected || !(sc.cost < h.cost)) break;
      const bool small = h.cost - sc.cost < 1e-3 * h.cost;
      h = {Hn, sc.cost, sc.inliers, sc.tight};
      moved = true;
      e2_.swap(e2_next_);
      if (small) break;
    }
    if (framed) {
      if (!moved) return;
      Score points;
      points.cost = h.cost, points.inliers = h.inliers, points.tight = h.tight;
      const Score sc =
          with_frames(h.H, cols_, e2_.data(), thr2_, std::numeric_limits<double>::infinity(), points, &bad_);
      h = {h.H, sc.cost, sc.inliers, sc.tight};
    }
    if (h.cost < best_.cost) best_ = h;
  }

  static constexpr double kSprtA = 1000;
  static constexpr int kSampleSize = 4;
  static constexpr long kDrawsPerModel = 10;
  static constexpr long kFramedDrawsPerModel = 20;
  static constexpr int kGuidedTries = 20;
  static constexpr double kHardBelow = 0.01;
  const Eigen::Matrix2Xd& s_;
  const Eigen::Matrix2Xd& d_;
  const double thr2_;
  const RobustHomographyOptions& o_;
  const int n_;
  Rng rng_;
  const std::vector<int> order_;
  const MatchFrames* const source_frames_;
  const double ks_, kd_;
  Columns cols_;                    // frames (cols_.f) only once use_frames() is called
  FrameColumns frames_;             // the same frames in the matches' own order
  MatchSimilarities similarities_;
  Hypothesis best_;
  long needed_;
  const double log_fail_;
  Sprt sprt_;
  double delta_sum_ = 0.04, delta_models_ = 4;
  int best_sample_inliers_ = 0;
  double best_sample_cost_ = std::numeric_limits<double>::infinity();
  Eigen::Matrix3d best_sample_H_;
  std::vector<double> e2_ = std::vector<double>(n_), e2_next_ = std::vector<double>(n_);  // local optimisation's errors
  std::vector<double> bad_ = std::vector<double>(n_);  // with_frames' scratch
  const std::vector<Eigen::Vector2d> corners_ = box_corners(s_);
};

// The best model refitted by least-squares DLT on its inliers, twice (the second time on the
// inliers of the first refit); a refit is kept unless it scores much worse (1.5x) than the model.
Eigen::Matrix3d refit_on_inliers(const Eigen::Matrix3d& H0, const Eigen::Matrix2Xd& s, const Eigen::Matrix2Xd& d,
                                 const Columns& cols, double thr2) {
  Eigen::Matrix3d H = H0;
  for (int round = 0; round < 2; ++round) {
    Eigen::Matrix3d Hn;
    if (!least_squares_dlt(s, d, &H, thr2, &Hn)) break;
    int a = 0, b = 0;
    if (msac_cost(Hn, cols, thr2, std::numeric_limits<double>::infinity(), &a) <=
        msac_cost(H, cols, thr2, std::numeric_limits<double>::infinity(), &b) * 1.5)
      H = Hn;
  }
  return H;
}

// The final fit at the matches' own noise level. Every match within t carries noise, and those
// near t are as likely wrong as right (on real pairs: a second structure a few px off, matches
// on repeated texture), so a fit on all of them at t is pulled off the plane. The noise sigma is
// read from the median Sampson error of the matches within t (for Gaussian noise in both points
// the error has a Rayleigh distribution, median 1.1774 sigma), the fit then made by LM on the
// Sampson error over the matches within min(t, 3 sigma), twice, the second time with the set
// chosen by the first fit. (Measured on the Oxford pairs: docs/geometry.md.) On wide-baseline
// pairs the Sampson error is also the fairer test of who is an inlier: the forward error of a
// match grows with H's local scale there, so matches where H magnifies fail a fixed t on it.
// With exact source points (src_measured false: a model, maybe in other units) the same on the
// forward transfer error. Frames scaled by ks (src) and kd (dst) units per pixel; t in pixels.
Eigen::Matrix3d refine_at_noise_scale(const Eigen::Matrix3d& H0, const Eigen::Matrix2Xd& s, const Eigen::Matrix2Xd& d,
                                      double ks, double kd, double t, bool src_measured) {
  Eigen::Matrix3d H = H0;
  std::vector<double> within;
  std::vector<Eigen::Index> chosen, previous;
  for (int round = 0; round < 2; ++round) {
    Eigen::VectorXd e2;
    if (src_measured) {
      e2 = sampson_squared_errors(H, s, d, ks, kd);
    } else {
      e2.resize(s.cols());
      for (Eigen::Index i = 0; i < s.cols(); ++i) e2(i) = transfer_sq(H, s.col(i), d.col(i)) / (kd * kd);
    }
    within.clear();
    for (Eigen::Index i = 0; i < e2.size(); ++i)
      if (e2(i) < t * t) within.push_back(e2(i));
    if (within.size() < 8) break;
    const auto mid = within.begin() + within.size() / 2;
    std::nth_element(within.begin(), mid, within.end());
    const double sigma = std::sqrt(*mid) / 1.1774;
    const double t_fit = std::min(t, 3 * sigma);
    previous.swap(chosen);
    chosen.clear();
    for (Eigen::Index i = 0; i < e2.size(); ++i)
      if (e2(i) < t_fit * t_fit) chosen.push_back(i);
    if (chosen.size() < 8 || chosen == previous) break;  // too few, or the fit is already on this set
    Eigen::Matrix2Xd si(2, chosen.size()), di(2, chosen.size());
    for (std::size_t k = 0; k < chosen.size(); ++k) si.col(k) = s.col(chosen[k]), di.col(k) = d.col(chosen[k]);
    // The second fit starts near the optimum: a few steps.
    H = src_measured ? refine_homography_sampson(H, si, di, ks, kd, round == 0 ? 10 : 5)
                     : refine_homography(H, si, di, round == 0 ? 10 : 5);
  }
  return H;
}

// H (normalised frames) back in pixels, with its inliers and their RMS error; not found when H
// has fewer than 4 inliers or is not finite in pixels.
RobustHomography pixel_result(const Eigen::Matrix3d& H, const Eigen::Matrix2Xd& s, const Eigen::Matrix2Xd& d,
                              const Eigen::Matrix3d& Ts, const Eigen::Matrix3d& Td, double thr2, int iterations) {
  const int n = int(s.cols());
  RobustHomography result;
  result.inliers.assign(n, 0);
  result.iterations = iterations;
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

}  // namespace

namespace {

// Both find_homography calls: frames null for points only.
RobustHomography estimate(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst, const MatchFrames* frames,
                          const RobustHomographyOptions& o) {
  check_inputs(src, dst);
  check_options(o);
  RobustHomography none;
  none.inliers.assign(src.cols(), 0);
  // Work in Hartley-normalised coordinates; the threshold scales with dst's normalisation.
  Eigen::Matrix3d Ts, Td;
  try {
    Ts = hartley_normalisation(src);
    Td = hartley_normalisation(dst);
  } catch (const InvalidInput&) {
    return none;  // all points coincide: no homography
  }
  const Eigen::Matrix2Xd s = (Ts.topLeftCorner<2, 2>() * src).colwise() + Ts.topRightCorner<2, 1>();
  const Eigen::Matrix2Xd d = (Td.topLeftCorner<2, 2>() * dst).colwise() + Td.topRightCorner<2, 1>();
  const double thr = o.threshold_px * Td(0, 0);
  const double thr2 = thr * thr;
  const double ks = Ts(0, 0), kd = Td(0, 0);

  int iterations = 0;
  SampleSearch search(s, d, thr2, o, frames, ks, kd);
  const Hypothesis best = search.run(&iterations);
  none.iterations = iterations;
  if (best.inliers < 4) return none;
  // The refits may lose a model with few inliers (a fit on 8 matches of which 4 fit it pulled
  // off them): then the step before them is the answer, never "not found" for a found model.
  // The frames chose the model; the fits and the inliers are the points' alone, as without frames.
  // (With the frames' test in them too: Oxford boat 1->6 11.76 -> 11.80 px with SURF, 11.31 ->
  // 11.38 with SIFT; graf 1->4 with SURF 0.673 -> 0.701 px over 40 seeds' median.)
  const Eigen::Matrix3d refit = refit_on_inliers(best.H, s, d, search.columns(), thr2);
  if (o.final_refinement) {
    const RobustHomography r = pixel_result(
        refine_at_noise_scale(refit, s, d, ks, kd, o.threshold_px, o.src_measured), s, d, Ts, Td, thr2, iterations);
    if (r.found) return r;
  }
  const RobustHomography r = pixel_result(refit, s, d, Ts, Td, thr2, iterations);
  return r.found ? r : pixel_result(best.H, s, d, Ts, Td, thr2, iterations);
}

void check_frames(const MatchFrames& f, Eigen::Index n, const RobustHomographyOptions& o) {
  if (f.scale_ratio.size() != n || f.src_angle.size() != n || f.dst_angle.size() != n)
    throw InvalidInput("find_homography: one frame per correspondence");
  if (!f.src_angle.allFinite() || !f.dst_angle.allFinite() || !(f.scale_ratio.array() > 0).all() ||
      !f.scale_ratio.allFinite())
    throw InvalidInput("find_homography: frame angles must be finite and scale ratios positive");
  if (!(o.frame_angle_tolerance_deg > 0 && o.frame_angle_tolerance_deg < 90))
    throw InvalidInput("find_homography: frame_angle_tolerance_deg must be in (0, 90)");
  if (!(o.frame_scale_tolerance > 1) || !std::isfinite(o.frame_scale_tolerance))
    throw InvalidInput("find_homography: frame_scale_tolerance must be above 1");
  if (!(o.sample_angle_tolerance_deg > 0 && o.sample_angle_tolerance_deg <= 180))
    throw InvalidInput("find_homography: sample_angle_tolerance_deg must be in (0, 180]");
  if (!(o.sample_scale_tolerance > 1) || !std::isfinite(o.sample_scale_tolerance))
    throw InvalidInput("find_homography: sample_scale_tolerance must be above 1");
  if (!(o.frame_lo_margin >= 0) || !std::isfinite(o.frame_lo_margin))
    throw InvalidInput("find_homography: frame_lo_margin must be >= 0");
}

}  // namespace

RobustHomography find_homography(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst,
                                 const RobustHomographyOptions& o) {
  return estimate(src, dst, nullptr, o);
}

RobustHomography find_homography(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst, const MatchFrames& frames,
                                 const RobustHomographyOptions& o) {
  check_frames(frames, src.cols(), o);
  return estimate(src, dst, &frames, o);
}

}  // namespace semtwin::geometry
