#include "collision/gjk.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace semtwin {

Eigen::Vector3d ConvexSolid::support(const Eigen::Vector3d& d) const {
  const Eigen::Matrix3d& R = chamber_from_solid.linear();
  const Eigen::Vector3d local = R.transpose() * d;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  switch (kind) {
    case Kind::Box:
      p = Eigen::Vector3d(local.x() >= 0 ? half_size.x() : -half_size.x(), local.y() >= 0 ? half_size.y() : -half_size.y(),
                          local.z() >= 0 ? half_size.z() : -half_size.z());
      break;
    case Kind::Sphere: {
      const double n = local.norm();
      p = n > 0 ? Eigen::Vector3d(local * (radius / n)) : Eigen::Vector3d(radius, 0, 0);
      break;
    }
    case Kind::Frustum: {
      // The farther of the two rims' points in the direction's horizontal part.
      const double rho = std::hypot(local.x(), local.y());
      const Eigen::Vector2d u = rho > 0 ? Eigen::Vector2d(local.x() / rho, local.y() / rho) : Eigen::Vector2d(0, 0);
      const Eigen::Vector3d bottom(r0 * u.x(), r0 * u.y(), -half_height), top(r1 * u.x(), r1 * u.y(), half_height);
      p = local.dot(top) >= local.dot(bottom) ? top : bottom;
      break;
    }
  }
  return chamber_from_solid * p;
}

namespace {

// A vertex of the Minkowski difference a - b, with the two support points it came from.
struct Vertex {
  Eigen::Vector3d w, a, b;
};

// The simplex and the barycentric weights of its point nearest the origin.
struct Simplex {
  std::array<Vertex, 4> v;
  std::array<double, 4> weight{};
  int size = 0;
  Eigen::Vector3d closest() const {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int i = 0; i < size; ++i) c += weight[i] * v[i].w;
    return c;
  }
};

// Keeps only the vertices with non-zero weight.
void keep(Simplex& s, std::initializer_list<std::pair<int, double>> used) {
  Simplex out;
  for (const auto& [index, w] : used) {
    out.v[out.size] = s.v[index];
    out.weight[out.size] = w;
    ++out.size;
  }
  s = out;
}

void nearest_on_segment(Simplex& s, int i, int j) {
  const Eigen::Vector3d a = s.v[i].w, ab = s.v[j].w - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp(-a.dot(ab) / len2, 0.0, 1.0) : 0.0;
  if (t <= 0) keep(s, {{i, 1.0}});
  else if (t >= 1) keep(s, {{j, 1.0}});
  else keep(s, {{i, 1 - t}, {j, t}});
}

// The origin's nearest point on triangle (i, j, k) by its Voronoi regions (Ericson, Real-Time
// Collision Detection, 5.1.5), with p the origin.
void nearest_on_triangle(Simplex& s, int i, int j, int k) {
  const Eigen::Vector3d a = s.v[i].w, b = s.v[j].w, c = s.v[k].w;
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = -a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return keep(s, {{i, 1.0}});
  const Eigen::Vector3d bp = -b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return keep(s, {{j, 1.0}});
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double t = d1 / (d1 - d3);
    return keep(s, {{i, 1 - t}, {j, t}});
  }
  const Eigen::Vector3d cp = -c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return keep(s, {{k, 1.0}});
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double t = d2 / (d2 - d6);
    return keep(s, {{i, 1 - t}, {k, t}});
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return keep(s, {{j, 1 - t}, {k, t}});
  }
  const double sum = va + vb + vc;
  if (!(sum > 0)) return nearest_on_segment(s, i, j);  // degenerate (flat) triangle
  const double v = vb / sum, w = vc / sum;
  keep(s, {{i, 1 - v - w}, {j, v}, {k, w}});
}

// Returns false if the origin lies inside the tetrahedron; otherwise reduces the simplex to the
// nearest point on the faces that face the origin.
bool nearest_on_tetrahedron(Simplex& s) {
  static constexpr int faces[4][4] = {{0, 1, 2, 3}, {0, 1, 3, 2}, {0, 2, 3, 1}, {1, 2, 3, 0}};
  // The origin's barycentric weights: inside only if the tetrahedron has volume and they are all
  // non-negative. A flat one (rounding can make every face seem to face away from the origin) is
  // searched face by face.
  Eigen::Matrix3d m;
  m << s.v[1].w - s.v[0].w, s.v[2].w - s.v[0].w, s.v[3].w - s.v[0].w;
  const double scale = std::max({m.col(0).norm(), m.col(1).norm(), m.col(2).norm()});
  const double volume = m.determinant();
  if (std::abs(volume) > 1e-9 * scale * scale * scale) {
    const Eigen::Vector3d l = m.inverse() * (-s.v[0].w);
    const double l0 = 1 - l.sum();
    if (l0 >= 0 && (l.array() >= 0).all()) {
      s.weight = {l0, l.x(), l.y(), l.z()};
      return false;
    }
  }
  bool outside_any = false;
  double best = std::numeric_limits<double>::infinity();
  Simplex best_simplex;
  for (const auto& f : faces) {
    const Eigen::Vector3d a = s.v[f[0]].w;
    const Eigen::Vector3d n = (s.v[f[1]].w - a).cross(s.v[f[2]].w - a);
    const double origin_side = n.dot(-a), other_side = n.dot(s.v[f[3]].w - a);
    // The origin is beyond this face if it lies on the side away from the fourth vertex (a flat
    // tetrahedron has every face facing it).
    if (std::abs(volume) > 1e-9 * scale * scale * scale && origin_side * other_side > 0) continue;
    outside_any = true;
    Simplex t = s;
    nearest_on_triangle(t, f[0], f[1], f[2]);
    const double d = t.closest().squaredNorm();
    if (d < best) {
      best = d;
      best_simplex = t;
    }
  }
  if (!outside_any) {  // on the boundary by rounding: the nearest face is at (about) zero anyway
    for (const auto& f : faces) {
      Simplex t = s;
      nearest_on_triangle(t, f[0], f[1], f[2]);
      const double d = t.closest().squaredNorm();
      if (d < best) {
        best = d;
        best_simplex = t;
      }
    }
  }
  s = best_simplex;
  return true;
}

}  // namespace

GjkResult gjk_distance(const ConvexSolid& a, const ConvexSolid& b, double tolerance, int max_iterations) {
  GjkResult r;
  Simplex s;
  Eigen::Vector3d v = a.centre() - b.centre();
  if (v.squaredNorm() < 1e-24) v = Eigen::Vector3d::UnitX();
  // Start from one vertex of the difference.
  {
    Vertex x{Eigen::Vector3d::Zero(), a.support(-v), b.support(v)};
    x.w = x.a - x.b;
    s.v[0] = x;
    s.weight[0] = 1;
    s.size = 1;
    v = x.w;
  }
  double lower = 0;
  for (r.iterations = 1; r.iterations <= max_iterations; ++r.iterations) {
    const double vv = v.squaredNorm();
    if (vv < 1e-24) {  // the origin is on the simplex: touching or overlapping
      r.intersecting = true;
      break;
    }
    const double vn = std::sqrt(vv);
    Vertex x{Eigen::Vector3d::Zero(), a.support(-v), b.support(v)};
    x.w = x.a - x.b;
    // Every point of the difference lies on the far side of the plane through w normal to v:
    // v.w / |v| bounds the distance from below.
    lower = std::max(lower, x.w.dot(v) / vn);
    if (vn - lower <= tolerance) break;
    bool known = false;
    for (int i = 0; i < s.size; ++i) known = known || (s.v[i].w - x.w).squaredNorm() < 1e-24;
    if (known) break;  // no new direction: converged as far as arithmetic goes
    s.v[s.size] = x;
    ++s.size;
    const Simplex before = s;
    if (s.size == 2) nearest_on_segment(s, 0, 1);
    else if (s.size == 3) nearest_on_triangle(s, 0, 1, 2);
    else if (!nearest_on_tetrahedron(s)) {  // the origin inside: weights give a point in both solids
      r.intersecting = true;
      break;
    }
    const Eigen::Vector3d next = s.closest();
    if (next.squaredNorm() >= vv * (1 - 1e-14)) {  // no progress: keep the previous simplex
      s = before;
      s.size -= 1;
      break;
    }
    v = next;
  }
  r.point_a = Eigen::Vector3d::Zero();
  r.point_b = Eigen::Vector3d::Zero();
  double total = 0;
  for (int i = 0; i < s.size; ++i) total += s.weight[i];
  for (int i = 0; i < s.size; ++i) {
    r.point_a += s.weight[i] / total * s.v[i].a;
    r.point_b += s.weight[i] / total * s.v[i].b;
  }
  if (r.intersecting) {  // point_a and point_b: the same point, in (or on) both solids
    r.point_b = r.point_a;
    r.distance = r.lower_bound = 0;
    return r;
  }
  r.distance = v.norm();
  r.lower_bound = std::clamp(lower, 0.0, r.distance);
  return r;
}

}  // namespace semtwin
