#include "geometry/refine_pose.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"

namespace semtwin::geometry {

namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

inline double weight(Loss loss, double r2, double c) {
  switch (loss) {
    case Loss::squared: return 1.0;
    case Loss::huber: return r2 <= c * c ? 1.0 : c / std::sqrt(r2);
    case Loss::cauchy: return 1.0 / (1.0 + r2 / (c * c));
  }
  return 1.0;
}

inline double rho(Loss loss, double r2, double c) {
  switch (loss) {
    case Loss::squared: return r2;
    case Loss::huber: {
      const double r = std::sqrt(r2);
      return r <= c ? r2 : 2 * c * r - c * c;
    }
    case Loss::cauchy: return c * c * std::log1p(r2 / (c * c));
  }
  return r2;
}

struct Linearisation {
  Mat6 JtJ;
  Vec6 Jtr;
  double cost = 0;      // sum rho
  bool in_front = true;
  double* r2 = nullptr;  // squared residual norm per point (valid when in_front); storage owned by the caller
};

// The common case (squared loss, no skew) with the zeros of the interaction matrix left out:
// ju = fx (-xy, 1 + x^2, -y, 1/z, 0, -x/z), jv = fy (-(1 + y^2), xy, x, 0, 1/z, -y/z), so that
// (JtJ)_34 = 0 and the rows of t_x and t_y take one product each. Two points at a time in
// two-lane vectors (SSE2 on x86-64, NEON on ARM; GCC/Clang vector extensions), or four at a time
// in four-lane vectors where the processor has AVX2 (chosen at run time: the build has no -march),
// the rest one by one: the sums over points do not vectorise by themselves (floating-point
// addition is not reassociated), so each lane keeps its own sums, added at the end.
using V2 = double __attribute__((vector_size(16)));
using V4 = double __attribute__((vector_size(32)));
#define SEMTWIN_INLINE inline __attribute__((always_inline))

template <typename T>
struct NormalSums {
  T A[20] = {};  // upper triangle of JtJ without (3,4): 00 01 02 03 04 05 11 12 13 14 15 22 23 24 25 33 35 44 45 55
  T g[6] = {};
  T cost = {};
};

struct SquaredModel {
  double r00, r01, r02, r10, r11, r12, r20, r21, r22, t0, t1, t2, fx, fy, cx, cy;
  // One point (or one per lane, T = V2 or V4): cost, r2, and if `jacobian` the sums; z for the
  // caller's test of z > 0 (every lane).
  template <typename T>
  SEMTWIN_INLINE void point(T X0, T X1, T X2, T u, T v, bool jacobian, NormalSums<T>* S, T* r2_out, T* z_out) const {
    const T pz = r20 * X0 + r21 * X1 + r22 * X2 + t2;
    *z_out = pz;
    const T iz = 1.0 / pz;
    const T xn = (r00 * X0 + r01 * X1 + r02 * X2 + t0) * iz;
    const T yn = (r10 * X0 + r11 * X1 + r12 * X2 + t1) * iz;
    const T ru = fx * xn + cx - u, rv = fy * yn + cy - v;
    const T r2 = ru * ru + rv * rv;
    *r2_out = r2;
    S->cost += r2;
    if (!jacobian) return;
    const T xy = xn * yn;
    const T u0 = -fx * xy, u1 = fx * (1 + xn * xn), u2 = -fx * yn, u3 = fx * iz, u5 = -fx * xn * iz;
    const T v0 = -fy * (1 + yn * yn), v1 = fy * xy, v2 = fy * xn, v4 = fy * iz, v5 = -fy * yn * iz;
    T* A = S->A;
    A[0] += u0 * u0 + v0 * v0;
    A[1] += u0 * u1 + v0 * v1;
    A[2] += u0 * u2 + v0 * v2;
    A[3] += u0 * u3;
    A[4] += v0 * v4;
    A[5] += u0 * u5 + v0 * v5;
    A[6] += u1 * u1 + v1 * v1;
    A[7] += u1 * u2 + v1 * v2;
    A[8] += u1 * u3;
    A[9] += v1 * v4;
    A[10] += u1 * u5 + v1 * v5;
    A[11] += u2 * u2 + v2 * v2;
    A[12] += u2 * u3;
    A[13] += v2 * v4;
    A[14] += u2 * u5 + v2 * v5;
    A[15] += u3 * u3;
    A[16] += u3 * u5;
    A[17] += v4 * v4;
    A[18] += v4 * v5;
    A[19] += u5 * u5 + v5 * v5;
    T* g = S->g;
    g[0] += u0 * ru + v0 * rv;
    g[1] += u1 * ru + v1 * rv;
    g[2] += u2 * ru + v2 * rv;
    g[3] += u3 * ru;
    g[4] += v4 * rv;
    g[5] += u5 * ru + v5 * rv;
  }
};

// Lane l of a W-lane vector from p[l * stride].
// (Written through a pointer: returning a four-lane vector from a function compiled without AVX
// would be an ABI question, and GCC warns about it.)
template <typename V, int W>
SEMTWIN_INLINE void load_lanes(V* v, const double* p, int stride) {
  for (int l = 0; l < W; ++l) (*v)[l] = p[l * stride];
}

// The points [0, n - n % W) W at a time, their sums added into S and r2 written; false as soon as
// a point is at or behind the camera.
template <typename V, int W>
SEMTWIN_INLINE bool sum_points(const SquaredModel& m, const double* Xp, const double* xp, Eigen::Index n,
                               bool jacobian, double* r2_out, NormalSums<double>* S) {
  NormalSums<V> SV;
  for (Eigen::Index i = 0; i + W <= n; i += W) {
    const double* a = Xp + 3 * i;
    const double* b = xp + 2 * i;
    V X0, X1, X2, u, v, r2, pz;
    load_lanes<V, W>(&X0, a, 3);
    load_lanes<V, W>(&X1, a + 1, 3);
    load_lanes<V, W>(&X2, a + 2, 3);
    load_lanes<V, W>(&u, b, 2);
    load_lanes<V, W>(&v, b + 1, 2);
    m.point(X0, X1, X2, u, v, jacobian, &SV, &r2, &pz);
    for (int l = 0; l < W; ++l) {
      if (!(pz[l] > 0)) return false;
      r2_out[i + l] = r2[l];
    }
  }
  for (int l = 0; l < W; ++l) {
    for (int k = 0; k < 20; ++k) S->A[k] += SV.A[k][l];
    for (int k = 0; k < 6; ++k) S->g[k] += SV.g[k][l];
    S->cost += SV.cost[l];
  }
  return true;
}

bool sum_points_sse2(const SquaredModel& m, const double* Xp, const double* xp, Eigen::Index n, bool jacobian,
                     double* r2_out, NormalSums<double>* S) {
  return sum_points<V2, 2>(m, Xp, xp, n, jacobian, r2_out, S);
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
__attribute__((target("avx2,fma"))) bool sum_points_avx2(const SquaredModel& m, const double* Xp, const double* xp,
                                                         Eigen::Index n, bool jacobian, double* r2_out,
                                                         NormalSums<double>* S) {
  return sum_points<V4, 4>(m, Xp, xp, n, jacobian, r2_out, S);
}
const bool kHaveAvx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
constexpr int kWide = 4;
#else
constexpr bool kHaveAvx2 = false;
constexpr int kWide = 2;
bool sum_points_avx2(const SquaredModel&, const double*, const double*, Eigen::Index, bool, double*, NormalSums<double>*) {
  return false;
}
#endif

void linearise_squared(const Eigen::Matrix3Xd& X, const Eigen::Matrix2Xd& x, const Camera& cam, const Pose& P,
                       bool jacobian, Linearisation* L) {
  const SquaredModel m{P.R(0, 0), P.R(0, 1), P.R(0, 2), P.R(1, 0), P.R(1, 1), P.R(1, 2), P.R(2, 0), P.R(2, 1),
                       P.R(2, 2), P.t.x(),    P.t.y(),    P.t.z(),    cam.fx,     cam.fy,     cam.cx,     cam.cy};
  const double* Xp = X.data();
  const double* xp = x.data();
  const Eigen::Index n = X.cols();
  double* r2 = L->r2;
  NormalSums<double> S;
  const int W = kHaveAvx2 ? kWide : 2;
  const bool ok = kHaveAvx2 ? sum_points_avx2(m, Xp, xp, n, jacobian, r2, &S) : sum_points_sse2(m, Xp, xp, n, jacobian, r2, &S);
  bool in_front = ok;
  for (Eigen::Index i = n - n % W; in_front && i < n; ++i) {
    double r2i, pz;
    m.point(Xp[3 * i], Xp[3 * i + 1], Xp[3 * i + 2], xp[2 * i], xp[2 * i + 1], jacobian, &S, &r2i, &pz);
    in_front = pz > 0;
    r2[i] = r2i;
  }
  if (!in_front) {
    L->in_front = false;
    L->cost = std::numeric_limits<double>::infinity();
    return;
  }
  L->cost = S.cost;
  if (!jacobian) return;
  // Unpack the upper triangle (row, column) in the order NormalSums keeps it, (3,4) being 0.
  static const int kRow[20] = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 4, 4, 5};
  static const int kCol[20] = {0, 1, 2, 3, 4, 5, 1, 2, 3, 4, 5, 2, 3, 4, 5, 3, 5, 4, 5, 5};
  L->JtJ(3, 4) = L->JtJ(4, 3) = 0;
  for (int k = 0; k < 20; ++k) L->JtJ(kRow[k], kCol[k]) = L->JtJ(kCol[k], kRow[k]) = S.A[k];
  for (int c = 0; c < 6; ++c) L->Jtr[c] = S.g[c];
}

// One pass over the points: robust cost, and (if wanted) the weighted normal equations.
void linearise(const Eigen::Matrix3Xd& X, const Eigen::Matrix2Xd& x, const Camera& cam, const Pose& P,
               const RefineOptions& o, bool jacobian, Linearisation* L) {
  L->cost = 0;
  L->in_front = true;
  if (jacobian) L->JtJ.setZero(), L->Jtr.setZero();
  if (o.loss == Loss::squared && cam.skew == 0) {
    linearise_squared(X, x, cam, P, jacobian, L);
    return;
  }
  double ju[6], jv[6];
  double A[21] = {0}, g[6] = {0};
  for (Eigen::Index i = 0; i < X.cols(); ++i) {
    const Eigen::Vector3d p = P.R * X.col(i) + P.t;
    if (!(p.z() > 0)) {
      L->in_front = false;
      L->cost = std::numeric_limits<double>::infinity();
      return;
    }
    const double iz = 1.0 / p.z();
    const double xn = p.x() * iz, yn = p.y() * iz;
    const double ru = cam.fx * xn + cam.skew * yn + cam.cx - x(0, i);
    const double rv = cam.fy * yn + cam.cy - x(1, i);
    const double r2 = ru * ru + rv * rv;
    L->r2[i] = r2;
    L->cost += rho(o.loss, r2, o.loss_scale_px);
    if (!jacobian) continue;
    const double w = weight(o.loss, r2, o.loss_scale_px);
    // d(xn, yn)/d(w, v) for p -> p + w x p + v: the point's interaction matrix,
    //   dxn = (-xn yn, 1 + xn^2, -yn, 1/z, 0, -xn/z),  dyn = (-(1 + yn^2), xn yn, xn, 0, 1/z, -yn/z);
    // then u = fx xn + skew yn + cx, v = fy yn + cy.
    const double xy = xn * yn;
    const double dx[6] = {-xy, 1 + xn * xn, -yn, iz, 0, -xn * iz};
    const double dy[6] = {-(1 + yn * yn), xy, xn, 0, iz, -yn * iz};
    for (int k = 0; k < 6; ++k) {
      ju[k] = cam.fx * dx[k] + cam.skew * dy[k];
      jv[k] = cam.fy * dy[k];
    }
    // The upper triangle by hand into local sums (no aliasing, kept in registers): Eigen's 6 x 6
    // rank updates are not inlined here.
    for (int c = 0, k = 0; c < 6; ++c) {
      const double wu = w * ju[c], wv = w * jv[c];
      for (int r = 0; r <= c; ++r, ++k) A[k] += wu * ju[r] + wv * jv[r];
      g[c] += wu * ru + wv * rv;
    }
  }
  if (jacobian && L->in_front)
    for (int c = 0, k = 0; c < 6; ++c) {
      for (int r = 0; r <= c; ++r, ++k) L->JtJ(r, c) = L->JtJ(c, r) = A[k];
      L->Jtr[c] = g[c];
    }
}

// Cholesky factorisation of a symmetric positive definite 6 x 6 matrix in place (lower triangle:
// A = L L^T); false if it is not positive definite (for the covariance).
bool cholesky6(Mat6* A) {
  Mat6& a = *A;
  for (int j = 0; j < 6; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k) d -= a(j, k) * a(j, k);
    if (!(d > 0)) return false;
    const double l = std::sqrt(d);
    a(j, j) = l;
    const double il = 1.0 / l;
    for (int i = j + 1; i < 6; ++i) {
      double v = a(i, j);
      for (int k = 0; k < j; ++k) v -= a(i, k) * a(j, k);
      a(i, j) = v * il;
    }
  }
  return true;
}
// The LM step's factorisation without square roots: A = L D L^T with L unit lower triangular
// (below the diagonal of A, in place) and the reciprocals of D in inv_d; false if A is not
// positive definite. One division per column is all the chain of dependencies waits for.
bool ldlt6(Mat6* A, double inv_d[6]) {
  Mat6& a = *A;
  double dk[6], ld[6];  // D, and L(j, k) d_k of the row being formed
  for (int j = 0; j < 6; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k) {
      ld[k] = a(j, k) * dk[k];
      d -= a(j, k) * ld[k];
    }
    if (!(d > 0)) return false;
    dk[j] = d;
    inv_d[j] = 1.0 / d;
    for (int i = j + 1; i < 6; ++i) {
      double v = a(i, j);
      for (int k = 0; k < j; ++k) v -= a(i, k) * ld[k];
      a(i, j) = v * inv_d[j];
    }
  }
  return true;
}
Vec6 ldlt6_solve(const Mat6& l, const double inv_d[6], const Vec6& b) {
  Vec6 y;
  for (int i = 0; i < 6; ++i) {
    double v = b[i];
    for (int k = 0; k < i; ++k) v -= l(i, k) * y[k];
    y[i] = v;
  }
  for (int i = 0; i < 6; ++i) y[i] *= inv_d[i];
  for (int i = 5; i >= 0; --i) {
    double v = y[i];
    for (int k = i + 1; k < 6; ++k) v -= l(k, i) * y[k];
    y[i] = v;
  }
  return y;
}

Pose apply_step(const Pose& P, const Vec6& d) {
  const Eigen::Matrix3d dR = rotation_from_vector(d.head<3>());
  return {dR * P.R, dR * P.t + d.tail<3>()};
}

}  // namespace

namespace detail {

Eigen::Matrix<double, 6, 6> pose_covariance(const RefinedPose& r) {
  Mat6 F = r.normal_matrix;
  if (!(r.sigma2 >= 0) || !cholesky6(&F)) return Mat6::Zero();
  // (L L^T)^-1 = L^-T L^-1: invert the triangle once (21 entries) instead of six solves.
  double Li[6][6] = {};
  for (int j = 0; j < 6; ++j) {
    Li[j][j] = 1.0 / F(j, j);
    for (int i = j + 1; i < 6; ++i) {
      double v = 0;
      for (int k = j; k < i; ++k) v -= F(i, k) * Li[k][j];
      Li[i][j] = v / F(i, i);
    }
  }
  Mat6 C;
  for (int a = 0; a < 6; ++a)
    for (int b = a; b < 6; ++b) {
      double v = 0;
      for (int k = b; k < 6; ++k) v += Li[k][a] * Li[k][b];
      C(a, b) = C(b, a) = r.sigma2 * v;
    }
  // t = exp(w) t0 + v  =>  dt = -[t]x w + v;  w in degrees.
  // G C G^T with G = [k I 0; M I], M = -[t]x, k = 180 / pi, by 3 x 3 blocks.
  const Eigen::Vector3d& t = r.pose.t;
  const double k = 180.0 / M_PI;
  Eigen::Matrix3d M;
  M << 0, t.z(), -t.y(), -t.z(), 0, t.x(), t.y(), -t.x(), 0;
  const Eigen::Matrix3d Crr = C.topLeftCorner<3, 3>(), Crt = C.topRightCorner<3, 3>(), Ctt = C.bottomRightCorner<3, 3>();
  const Eigen::Matrix3d CrrMt = Crr * M.transpose();
  Mat6 out;
  out.topLeftCorner<3, 3>() = k * k * Crr;
  out.topRightCorner<3, 3>() = k * (CrrMt + Crt);
  out.bottomLeftCorner<3, 3>() = out.topRightCorner<3, 3>().transpose();
  const Eigen::Matrix3d MCrt = M * Crt;
  out.bottomRightCorner<3, 3>() = M * CrrMt + MCrt + MCrt.transpose() + Ctt;
  return out;
}

Eigen::Matrix2Xd residuals(const Eigen::Matrix3Xd& X, const Eigen::Matrix2Xd& x, const Camera& cam, const Pose& P) {
  Eigen::Matrix2Xd r(2, X.cols());
  for (Eigen::Index i = 0; i < X.cols(); ++i) {
    const Eigen::Vector3d p = P.R * X.col(i) + P.t;
    const double xn = p.x() / p.z(), yn = p.y() / p.z();
    r(0, i) = cam.fx * xn + cam.skew * yn + cam.cx - x(0, i);
    r(1, i) = cam.fy * yn + cam.cy - x(1, i);
  }
  return r;
}

RefinedPose refine_pose_ideal(const Eigen::Matrix3Xd& X, const Eigen::Matrix2Xd& x, const Camera& cam,
                              const Pose& initial, const RefineOptions& o, EarlyStop* stop) {
  RefinedPose out;
  Pose P = initial;
  // Two linearisations, the accepted one and the trial, swapped by pointer (not by copy).
  // Their per-point residuals live on the stack for the usual small sets (no heap allocation).
  const Eigen::Index n = X.cols();
  constexpr Eigen::Index kStack = 128;
  double r2_stack[2 * kStack];
  std::vector<double> r2_heap;
  double* r2_store = r2_stack;
  if (n > kStack) r2_heap.resize(2 * n), r2_store = r2_heap.data();
  Linearisation buffers[2];
  buffers[0].r2 = r2_store;
  buffers[1].r2 = r2_store + n;
  Linearisation* cur = &buffers[0];
  Linearisation* trial = &buffers[1];
  linearise(X, x, cam, P, o, true, cur);
  double lambda = 1e-6;
  int it = 0;
  bool converged = false;
  if (cur->in_front) {
    const bool crossing_test = stop && stop->plane_normal.squaredNorm() > 0;
    for (; it < o.max_iterations; ++it) {
      if (stop && it == stop->after_iterations && cur->cost > stop->cost_above) {
        stop->reason = EarlyStop::Reason::not_competitive;
        break;
      }
      Mat6 A = cur->JtJ;
      A.diagonal() *= 1 + lambda;
      A.diagonal().array() += 1e-12;
      double inv_d[6];
      if (!ldlt6(&A, inv_d)) break;
      const Vec6 d = ldlt6_solve(A, inv_d, -cur->Jtr);
      if (!d.allFinite()) break;
      // Gauss-Newton's predicted decrease of the cost: when it is at rounding level, we are there.
      const double predicted = -(d.dot(cur->Jtr) + 0.5 * d.dot(cur->JtJ * d));
      if (predicted <= o.cost_tolerance * cur->cost || predicted <= 0) {
        converged = true;
        break;
      }
      const Pose Pn = apply_step(P, d);
      if (predicted <= o.last_step_tolerance * cur->cost) {
        // The last step: its cost only. cur keeps the Jacobian (for the covariance), r2 and cost
        // follow the pose.
        linearise(X, x, cam, Pn, o, false, trial);
        ++it;
        if (trial->in_front && trial->cost <= cur->cost) {
          P = Pn;
          cur->cost = trial->cost;
          std::swap(cur->r2, trial->r2);
        }
        converged = true;
        break;
      }
      linearise(X, x, cam, Pn, o, true, trial);
      const bool small = d.head<3>().norm() < o.step_tolerance &&
                         d.tail<3>().norm() < o.step_tolerance * std::max(1.0, P.t.norm());
      if (trial->in_front && trial->cost <= cur->cost) {
        P = Pn;
        std::swap(cur, trial);
        lambda = std::max(lambda * 0.1, 1e-12);
        if (small || cur->cost > (1 - o.cost_tolerance) * trial->cost) {  // no step left, or no decrease left
          converged = true;
          ++it;
          break;
        }
        if (crossing_test) {
          const Eigen::Vector3d n = P.R * stop->plane_normal;
          if (n.dot(stop->toward) > n.dot(stop->away)) {
            stop->reason = EarlyStop::Reason::crossed;
            ++it;
            break;
          }
        }
      } else {
        if (small) {
          converged = true;  // no smaller step can improve: at the optimum to rounding
          ++it;
          break;
        }
        lambda = lambda < 1e-4 ? 1e-4 : lambda * 10;
        if (lambda > 1e8) break;
      }
    }
  }
  out.pose = P;
  out.iterations = it;
  out.converged = converged;
  out.in_front = cur->in_front;
  // The accepted linearisation holds the residuals at P (recomputed only if P is not valid).
  Eigen::Map<Eigen::VectorXd> r2(cur->r2, n);
  if (!cur->in_front) r2 = residuals(X, x, cam, P).colwise().squaredNorm().transpose();
  out.errors_px = r2.cwiseSqrt();
  out.rms_px = std::sqrt(r2.sum() / double(n));
  if (cur->in_front && 2 * n > 6) {
    // sigma^2 from the weighted residuals; the covariance from the normal matrix.
    double wsum = 0;
    for (Eigen::Index i = 0; i < n; ++i) wsum += weight(o.loss, r2[i], o.loss_scale_px) * r2[i];
    out.sigma2 = wsum / double(2 * n - 6);
    out.normal_matrix = cur->JtJ;
    if (o.covariance) out.covariance = pose_covariance(out);
  }
  return out;
}

}  // namespace detail

RefinedPose refine_pose(const Eigen::Matrix3Xd& X, const Eigen::Matrix2Xd& image, const Camera& cam,
                        const Pose& initial, const RefineOptions& o) {
  if (X.cols() != image.cols())
    throw InvalidInput("refine_pose: object and image points differ in number (" + std::to_string(X.cols()) +
                       " vs " + std::to_string(image.cols()) + ")");
  if (X.cols() < 4) throw InvalidInput("refine_pose: needs at least 4 points, got " + std::to_string(X.cols()));
  if (!X.allFinite() || !image.allFinite()) throw InvalidInput("refine_pose: points must be finite");
  if (!(o.loss_scale_px > 0)) throw InvalidInput("refine_pose: loss_scale_px must be positive");
  if (!initial.R.allFinite() || !initial.t.allFinite()) throw InvalidInput("refine_pose: initial pose must be finite");
  if ((initial.R.transpose() * initial.R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || initial.R.determinant() < 0)
    throw InvalidInput("refine_pose: initial R is not a rotation");
  for (Eigen::Index i = 0; i < X.cols(); ++i)
    if (!((initial.R * X.col(i) + initial.t).z() > 0))
      throw InvalidInput("refine_pose: initial pose puts object point " + std::to_string(i) + " behind the camera");
  Eigen::Matrix2Xd ideal(2, image.cols());
  for (Eigen::Index i = 0; i < image.cols(); ++i) ideal.col(i) = cam.ideal_pixel(image.col(i));
  return detail::refine_pose_ideal(X, ideal, cam, initial, o);
}

}  // namespace semtwin::geometry
