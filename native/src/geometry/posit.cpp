#include "geometry/posit.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "geometry/point_checks.hpp"

namespace semtwin::geometry {

namespace {

constexpr double kPlanarTolerance = 1e-4;  // out-of-plane spread / in-plane spread

// Storage of n doubles per use, on the stack for the usual small sets (no heap allocation).
constexpr int kStackPoints = 128;
template <int PerPoint>
struct Scratch {
  double stack[PerPoint * kStackPoints];
  std::vector<double> heap;
  double* data(int n) {
    if (n <= kStackPoints) return stack;
    heap.resize(size_t(PerPoint) * size_t(n));
    return heap.data();
  }
};

// What every iteration needs, computed once per call (in place: a, b and mv point into store).
struct Setup {
  Setup() = default;
  Setup(const Setup&) = delete;
  Setup& operator=(const Setup&) = delete;
  int n = 0;
  int ref = 0;                 // index of M0
  Scratch<8> store;
  Eigen::Map<Eigen::Matrix3Xd> a{nullptr, 3, 0};  // a_i = M_i - M0
  Eigen::Map<Eigen::Matrix3Xd> b{nullptr, 3, 0};  // columns of B (pseudo-)inverse: I0 = sum_i b_i xi_i
  Eigen::Vector3d b_sum;       // sum_i b_i
  Eigen::Vector3d u;           // plane normal (coplanar)
  Eigen::Vector3d M0;
  // The iteration runs in a virtual camera rotated by Q so that M0's line of sight is its optical
  // axis (the scaled orthographic model holds best there); mv are the image points in it. Image
  // errors are measured in the real camera, on m.
  Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
  Eigen::Map<Eigen::Matrix2Xd> mv{nullptr, 2, 0};
  const Eigen::Matrix2Xd* m = nullptr;
  double fx = 1, fy = 1;
};

// The rotation taking the ray through (x, y) to the optical axis (0, 0, 1), about their common normal.
Eigen::Matrix3d rotation_to_axis(double x, double y) {
  const Eigen::Vector3d r = Eigen::Vector3d(x, y, 1).normalized();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d axis = r.cross(z);
  const double s = axis.norm(), c = r.dot(z);
  if (s < 1e-15) return Eigen::Matrix3d::Identity();
  // Rodrigues with the sine and cosine at hand: c I + s [k]x + (1 - c) k k^T.
  const Eigen::Vector3d k = axis / s;
  Eigen::Matrix3d K;
  K << 0, -k.z(), k.y(), k.z(), 0, -k.x(), -k.y(), k.x(), 0;
  return c * Eigen::Matrix3d::Identity() + s * K + (1 - c) * k * k.transpose();
}

struct Candidate {
  Eigen::Matrix3d R;
  Eigen::Vector3d T0;  // camera position of M0
  double s = 0;        // 1 / Z0
  double error = std::numeric_limits<double>::infinity();
  double rms = std::numeric_limits<double>::infinity();
  bool valid = false;
};

void make_setup(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& m, double fx, double fy, bool coplanar,
                Setup& st) {
  st.n = int(object.cols());
  double* store = st.store.data(st.n);
  new (&st.a) Eigen::Map<Eigen::Matrix3Xd>(store, 3, st.n);
  new (&st.b) Eigen::Map<Eigen::Matrix3Xd>(store + 3 * st.n, 3, st.n);
  new (&st.mv) Eigen::Map<Eigen::Matrix2Xd>(store + 6 * st.n, 2, st.n);
  st.m = &m;
  st.fx = fx, st.fy = fy;
  const Eigen::Vector3d c = object.rowwise().mean();
  (object.colwise() - c).colwise().squaredNorm().minCoeff(&st.ref);
  st.M0 = object.col(st.ref);
  st.Q = rotation_to_axis(m(0, st.ref), m(1, st.ref));
  for (int i = 0; i < st.n; ++i) st.mv.col(i) = (st.Q * Eigen::Vector3d(m(0, i), m(1, i), 1)).hnormalized();
  st.a = object.colwise() - st.M0;
  // S = a a^T by its six sums (the general product goes through Eigen's blocked kernel).
  double s00 = 0, s01 = 0, s02 = 0, s11 = 0, s12 = 0, s22 = 0;
  for (int i = 0; i < st.n; ++i) {
    const double x = st.a(0, i), y = st.a(1, i), z = st.a(2, i);
    s00 += x * x, s01 += x * y, s02 += x * z, s11 += y * y, s12 += y * z, s22 += z * z;
  }
  Eigen::Matrix3d S;
  S << s00, s01, s02, s01, s11, s12, s02, s12, s22;
  Eigen::Matrix3d P;
  if (coplanar) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(S);
    const Eigen::Matrix3d& V = es.eigenvectors();
    const Eigen::Vector3d& e = es.eigenvalues();
    st.u = V.col(0);
    P = V.col(1) * V.col(1).transpose() / e(1) + V.col(2) * V.col(2).transpose() / e(2);
  } else {
    P = S.inverse();
    st.u.setZero();
  }
  // b = P a column by column (the general product of a dynamic matrix goes through Eigen's
  // blocked kernel).
  for (int i = 0; i < st.n; ++i) st.b.col(i) = P * st.a.col(i);
  st.b_sum = st.b.rowwise().sum();
}

// Mean image distance (px) of a candidate; invalid if a point is at or behind the camera.
// Two points at a time in two-lane vectors (GCC/Clang vector extensions), the odd one last.
using V2 = double __attribute__((vector_size(16)));

void evaluate(const Setup& st, Candidate* c) {
  const Eigen::Matrix2Xd& m = *st.m;
  const Eigen::Matrix3d R = st.Q.transpose() * c->R;
  const Eigen::Vector3d T0 = st.Q.transpose() * c->T0;
  const double* A = st.a.data();
  const double* M = m.data();
  auto invalid = [c]() {
    c->valid = false;
    c->error = c->rms = std::numeric_limits<double>::infinity();
  };
  // Returns z; d2 the squared image distance (px^2).
  auto point = [&](auto a0, auto a1, auto a2, auto mx, auto my, auto* d2) {
    const auto pz = R(2, 0) * a0 + R(2, 1) * a1 + R(2, 2) * a2 + T0.z();
    const auto iz = 1.0 / pz;
    const auto du = st.fx * ((R(0, 0) * a0 + R(0, 1) * a1 + R(0, 2) * a2 + T0.x()) * iz - mx);
    const auto dv = st.fy * ((R(1, 0) * a0 + R(1, 1) * a1 + R(1, 2) * a2 + T0.y()) * iz - my);
    *d2 = du * du + dv * dv;
    return pz;
  };
  double sum = 0, sum2 = 0;
  V2 sum2v = {0, 0};
  int i = 0;
  for (; i + 1 < st.n; i += 2) {
    const double* p = A + 3 * i;
    const double* q = M + 2 * i;
    V2 d2;
    const V2 pz = point(V2{p[0], p[3]}, V2{p[1], p[4]}, V2{p[2], p[5]}, V2{q[0], q[2]}, V2{q[1], q[3]}, &d2);
    if (!(pz[0] > 0) || !(pz[1] > 0)) return invalid();
    sum += std::sqrt(d2[0]) + std::sqrt(d2[1]);
    sum2v += d2;
  }
  sum2 = sum2v[0] + sum2v[1];
  if (i < st.n) {
    double d2;
    const double pz = point(A[3 * i], A[3 * i + 1], A[3 * i + 2], M[2 * i], M[2 * i + 1], &d2);
    if (!(pz > 0)) return invalid();
    sum += std::sqrt(d2);
    sum2 += d2;
  }
  c->valid = std::isfinite(sum);
  c->error = c->valid ? sum / st.n : std::numeric_limits<double>::infinity();
  c->rms = c->valid ? std::sqrt(sum2 / st.n) : std::numeric_limits<double>::infinity();
}

// Only whether every point of the candidate is in front of the real camera (its error stays
// unknown): what the first candidates need, whose errors nothing reads.
void check_in_front(const Setup& st, Candidate* c) {
  const Eigen::Matrix3d R = st.Q.transpose() * c->R;
  const double z = (st.Q.transpose() * c->T0).z();
  const double* A = st.a.data();
  bool ok = true;
  for (int i = 0; i < st.n; ++i) ok &= R(2, 0) * A[3 * i] + R(2, 1) * A[3 * i + 1] + R(2, 2) * A[3 * i + 2] + z > 0;
  c->valid = ok;
}

// I0 = B xi, J0 = B eta for the current eps (n values; nullptr: all 0).
void solve_IJ(const Setup& st, const double* eps, Eigen::Vector3d* I0, Eigen::Vector3d* J0) {
  const auto& m = st.mv;
  Eigen::Vector3d sx = Eigen::Vector3d::Zero(), sy = Eigen::Vector3d::Zero();
  for (int i = 0; i < st.n; ++i) {
    const double w = eps ? 1 + eps[i] : 1.0;
    sx += st.b.col(i) * (m(0, i) * w);
    sy += st.b.col(i) * (m(1, i) * w);
  }
  const double x0 = m(0, st.ref), y0 = m(1, st.ref);
  *I0 = sx - x0 * st.b_sum;
  *J0 = sy - y0 * st.b_sum;
}

// A candidate pose from I and J (c.s > 0 if it could be formed); its image error only if `score`.
Candidate from_IJ(const Setup& st, const Eigen::Vector3d& I, const Eigen::Vector3d& J, bool orthonormalise,
                  bool score = true) {
  Candidate c;
  const double ni = I.norm(), nj = J.norm();
  if (!(ni > 0) || !(nj > 0) || !std::isfinite(ni) || !std::isfinite(nj)) return c;
  const Eigen::Vector3d i = I / ni, j = J / nj;
  Eigen::Vector3d k = i.cross(j);
  const double nk = k.norm();
  if (!(nk > 0)) return c;  // (s stays 0: no pose was formed)
  c.s = std::sqrt(ni * nj);
  k /= nk;
  c.R.row(0) = i;
  c.R.row(1) = j;
  c.R.row(2) = k;
  if (orthonormalise) c.R = nearest_rotation(c.R);
  const double Z0 = 1.0 / c.s;
  c.T0 = Eigen::Vector3d(st.mv(0, st.ref) * Z0, st.mv(1, st.ref) * Z0, Z0);
  if (score) evaluate(st, &c);
  return c;
}

// The two coplanar solutions for the current eps.
void coplanar_candidates(const Setup& st, const double* eps, Candidate out[2], bool score) {
  Eigen::Vector3d I0, J0;
  solve_IJ(st, eps, &I0, &J0);
  double lambda, mu;
  detail::coplanar_lambda_mu(I0, J0, &lambda, &mu);
  out[0] = from_IJ(st, I0 + lambda * st.u, J0 + mu * st.u, false, score);
  out[1] = from_IJ(st, I0 - lambda * st.u, J0 - mu * st.u, false, score);
}

void update_eps(const Setup& st, const Candidate& c, double* eps) {
  const Eigen::Vector3d k = c.R.row(2).transpose();
  Eigen::Map<Eigen::VectorXd>(eps, st.n).noalias() = c.s * (st.a.transpose() * k);
}

// max_i |a_i - b_i|
double max_abs_difference(const double* a, const double* b, int n) {
  return (Eigen::Map<const Eigen::VectorXd>(a, n) - Eigen::Map<const Eigen::VectorXd>(b, n)).lpNorm<Eigen::Infinity>();
}

PositBranch to_branch(const Setup& st, const Candidate& c, int iterations, bool converged) {
  PositBranch b;
  b.pose.R = st.Q.transpose() * c.R;
  b.pose.t = st.Q.transpose() * c.T0 - b.pose.R * st.M0;
  b.error_px = c.error;
  b.rms_px = c.rms;
  b.iterations = iterations;
  b.converged = converged;
  b.valid = c.valid;
  return b;
}

void order(PositResult* r) {
  if (!r->branches[0].valid || (r->branches[1].valid && r->branches[1].error_px < r->branches[0].error_px))
    std::swap(r->branches[0], r->branches[1]);
}

// Runs one branch from its first candidate until eps settles.
PositBranch iterate_coplanar(const Setup& st, Candidate c, const PositOptions& o) {
  Scratch<2> store;
  double* eps = store.data(st.n);
  double* eps_new = eps + st.n;
  update_eps(st, c, eps);
  int it = 1;
  bool converged = false;
  const bool by_error = o.branch_choice == BranchChoice::by_error;
  Candidate cand[2];
  while (it < o.max_iterations) {
    coplanar_candidates(st, eps, cand, by_error);
    ++it;
    int order_[2] = {0, 1};
    if (by_error) {
      if (cand[1].error < cand[0].error) std::swap(order_[0], order_[1]);
    } else {
      const Eigen::Vector3d k = c.R.row(2).transpose();
      if (cand[1].R.row(2).dot(k) > cand[0].R.row(2).dot(k)) std::swap(order_[0], order_[1]);
    }
    // Take the preferred solution if it keeps every point in front (1 + eps_i > 0), else the other.
    int pick = -1;
    for (int q : order_) {
      const Candidate& cq = cand[q];
      if (!(cq.s > 0) || (by_error && !cq.valid)) continue;
      update_eps(st, cq, eps_new);
      if ((Eigen::Map<const Eigen::VectorXd>(eps_new, st.n).array() > -1).all()) {
        pick = q;
        break;
      }
    }
    if (pick < 0) break;  // both solutions put points behind the camera: keep the last valid pose
    c = cand[pick];
    const double delta = max_abs_difference(eps_new, eps, st.n);
    std::swap(eps, eps_new);
    if (delta < o.tolerance) {
      converged = true;
      break;
    }
  }
  evaluate(st, &c);  // the error (and validity) in the real camera
  return to_branch(st, c, it, converged);
}

void check(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& image, const char* who) {
  const std::string w(who);
  if (object.cols() != image.cols())
    throw InvalidInput(w + ": object and image points differ in number (" + std::to_string(object.cols()) + " vs " +
                       std::to_string(image.cols()) + ")");
  if (object.cols() < 4) throw InvalidInput(w + ": needs at least 4 points, got " + std::to_string(object.cols()));
  if (!object.allFinite() || !image.allFinite()) throw InvalidInput(w + ": points must be finite");
  if (count_repeated(object) > 0) throw InvalidInput(w + ": repeated object points");
  if (count_repeated(image) > 0) throw InvalidInput(w + ": repeated image points");
  if (spread(object) < Spread::plane) throw InvalidInput(w + ": object points are collinear");
  if (spread(image) < Spread::plane) throw InvalidInput(w + ": image points are collinear");
}

Eigen::Matrix2Xd normalise(const Eigen::Matrix2Xd& px, const Camera& cam) {
  Eigen::Matrix2Xd n(2, px.cols());
  for (Eigen::Index i = 0; i < px.cols(); ++i) n.col(i) = cam.undistort(cam.normalised(px.col(i)));
  return n;
}

}  // namespace

namespace detail {

void coplanar_lambda_mu(const Eigen::Vector3d& I0, const Eigen::Vector3d& J0, double* lambda, double* mu) {
  // (lambda + i mu)^2 = re + i im: the principal square root (lambda >= 0, mu with the sign of im,
  // as rho (cos, sin) of half of atan2(im, re)), without trigonometry. The root from the
  // larger of |z| +- re first, the other part as im / 2 over it (no cancellation).
  const double re = J0.squaredNorm() - I0.squaredNorm();
  const double im = -2 * I0.dot(J0);
  const double r = std::sqrt(re * re + im * im);
  if (!(r > 0)) {
    *lambda = *mu = 0;
    return;
  }
  if (re >= 0) {
    *lambda = std::sqrt(0.5 * (r + re));
    *mu = im / (2 * *lambda);
  } else {
    *mu = std::copysign(std::sqrt(0.5 * (r - re)), im);
    *lambda = im / (2 * *mu);
  }
}

PositResult posit_coplanar_normalised(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& m, double fx, double fy,
                                      const PositOptions& o) {
  Setup st;
  make_setup(object, m, fx, fy, true, st);
  Candidate first[2];
  coplanar_candidates(st, nullptr, first, false);
  for (Candidate& c : first)
    if (c.s > 0) check_in_front(st, &c);
  PositResult r;
  for (int b = 0; b < 2; ++b)
    if (first[b].valid) r.branches[b] = iterate_coplanar(st, first[b], o);
  order(&r);
  return r;
}

PositResult posit_normalised(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& m, double fx, double fy,
                             const PositOptions& o) {
  Setup st;
  make_setup(object, m, fx, fy, false, st);
  Scratch<2> store;
  double* eps = store.data(st.n);
  double* eps_new = eps + st.n;
  std::fill(eps, eps + st.n, 0.0);
  Candidate c;
  int it = 0;
  bool converged = false;
  while (it < o.max_iterations) {
    Eigen::Vector3d I, J;
    solve_IJ(st, eps, &I, &J);
    Candidate next = from_IJ(st, I, J, true);
    ++it;
    if (!next.valid) break;
    c = next;
    update_eps(st, c, eps_new);
    const double delta = max_abs_difference(eps_new, eps, st.n);
    std::swap(eps, eps_new);
    if (delta < o.tolerance) {
      converged = true;
      break;
    }
  }
  PositResult r;
  if (c.valid) r.branches[0] = to_branch(st, c, it, converged);
  return r;
}

}  // namespace detail

PositResult posit_coplanar(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& image, const Camera& cam,
                           const PositOptions& o) {
  check(object, image, "posit_coplanar");
  if (spread(object, kPlanarTolerance) == Spread::volume)
    throw InvalidInput("posit_coplanar: object points are not coplanar (use posit)");
  return detail::posit_coplanar_normalised(object, normalise(image, cam), cam.fx, cam.fy, o);
}

PositResult posit(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& image, const Camera& cam,
                  const PositOptions& o) {
  check(object, image, "posit");
  if (spread(object, kPlanarTolerance) != Spread::volume)
    throw InvalidInput("posit: object points are coplanar (use posit_coplanar)");
  return detail::posit_normalised(object, normalise(image, cam), cam.fx, cam.fy, o);
}

PositResult pose_scaled_orthographic(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& image, const Camera& cam) {
  check(object, image, "pose_scaled_orthographic");
  PositOptions once;
  once.max_iterations = 1;
  const Eigen::Matrix2Xd m = normalise(image, cam);
  if (spread(object, kPlanarTolerance) == Spread::volume) return detail::posit_normalised(object, m, cam.fx, cam.fy, once);
  return detail::posit_coplanar_normalised(object, m, cam.fx, cam.fy, once);
}

}  // namespace semtwin::geometry
