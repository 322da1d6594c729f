#include "render/ray_scene.hpp"

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace semtwin::render {

RayScene::RayScene(const Setup& setup, const std::vector<Eigen::Isometry3d>& scene_from_bodies) {
  if (scene_from_bodies.size() != setup.bodies.size())
    throw InvalidInput("RayScene: " + std::to_string(scene_from_bodies.size()) + " body poses for " +
                       std::to_string(setup.bodies.size()) + " bodies");
  for (std::size_t b = 0; b < setup.bodies.size(); ++b) {
    for (const Shape& shape : setup.bodies[b].shapes) {
      Solid s;
      s.type = shape.type;
      switch (shape.type) {
        case ShapeType::Box: s.half = shape.size / 2; break;
        case ShapeType::Cylinder: s.half = {shape.radius, shape.radius, shape.height / 2}; break;
        case ShapeType::Sphere: s.half = Eigen::Vector3d::Constant(shape.radius); break;
        case ShapeType::Cone:
          s.half = {std::max(shape.radius, shape.radius_top), shape.radius_top, shape.height / 2};
          s.cone_bottom = shape.radius;
          break;
        default: ++skipped_; continue;
      }
      const Eigen::Isometry3d scene_from_shape = scene_from_bodies[b] * shape.body_from_shape;
      s.shape_from_scene = scene_from_shape.inverse();
      s.scene_from_shape_rotation = scene_from_shape.linear();
      s.centre = scene_from_shape.translation();
      s.bound_radius = s.half.norm();
      s.body = static_cast<int>(b);
      s.material = -1;
      for (std::size_t m = 0; m < setup.materials.size(); ++m)
        if (setup.materials[m].name == shape.material) s.material = static_cast<int>(m);
      solids_.push_back(s);
    }
  }
}

// A cone (or truncated cone) along z, radius cone_bottom at -h/2 and half.y() at +h/2, with caps:
// the nearest of its side's and caps' hits, in the shape frame.
bool RayScene::intersect_cone(const Solid& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double min_distance,
                              double max_distance, double& distance, Eigen::Vector3d& normal) {
  const double h2 = s.half.z(), r0 = s.cone_bottom, r1 = s.half.y();
  const double k = (r1 - r0) / (2 * h2), a = r0 + k * h2;  // r(z) = a + k z
  double best = max_distance;
  bool found = false;
  const double ra = a + k * o.z();
  const double A = d.x() * d.x() + d.y() * d.y() - k * k * d.z() * d.z();
  const double B = 2 * (o.x() * d.x() + o.y() * d.y() - k * d.z() * ra);
  const double C = o.x() * o.x() + o.y() * o.y() - ra * ra;
  auto side = [&](double t) {
    if (!(t > min_distance && t < best)) return;
    const Eigen::Vector3d p = o + t * d;
    if (std::abs(p.z()) > h2 || a + k * p.z() < 0) return;
    best = t;
    found = true;
    normal = Eigen::Vector3d(p.x(), p.y(), -k * (a + k * p.z())).normalized();
  };
  if (std::abs(A) > 1e-15) {
    const double disc = B * B - 4 * A * C;
    if (disc >= 0) {
      const double root = std::sqrt(disc);
      side((-B - root) / (2 * A));
      side((-B + root) / (2 * A));
    }
  } else if (std::abs(B) > 1e-15) {
    side(-C / B);
  }
  for (int cap = 0; cap < 2; ++cap) {
    const double z = cap ? h2 : -h2, r = cap ? r1 : r0;
    if (std::abs(d.z()) < 1e-15 || r <= 0) continue;
    const double t = (z - o.z()) / d.z();
    if (!(t > min_distance && t < best)) continue;
    const Eigen::Vector3d p = o + t * d;
    if (p.x() * p.x() + p.y() * p.y() > r * r) continue;
    best = t;
    found = true;
    normal = Eigen::Vector3d(0, 0, cap ? 1 : -1);
  }
  if (found) distance = best;
  return found;
}

bool RayScene::intersect(const Solid& s, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                         double min_distance, double max_distance, double& distance, Eigen::Vector3d& normal) {
  // The direction keeps its length in the shape frame (rigid), so distances carry over.
  const Eigen::Vector3d o = s.shape_from_scene * origin;
  const Eigen::Vector3d d = s.shape_from_scene.linear() * direction;
  if (s.type == ShapeType::Cone) return intersect_cone(s, o, d, min_distance, max_distance, distance, normal);
  if (s.type == ShapeType::Sphere) {
    const double b = o.dot(d), c = o.squaredNorm() - s.half.x() * s.half.x(), disc = b * b - c;
    if (disc < 0) return false;
    const double root = std::sqrt(disc);
    double t = -b - root;
    if (t <= min_distance) t = -b + root;
    if (t <= min_distance || t >= max_distance) return false;
    distance = t;
    normal = (o + t * d).normalized();
    return true;
  }
  // Boxes and cylinders: the interval of the ray inside each bounding condition (slabs; for the
  // cylinder the z slab and the infinite tube), entered at the latest entry.
  double t_enter = -std::numeric_limits<double>::infinity(), t_exit = std::numeric_limits<double>::infinity();
  Eigen::Vector3d enter_normal = Eigen::Vector3d::Zero();
  const int slabs = s.type == ShapeType::Box ? 3 : 1;
  for (int k = 0; k < slabs; ++k) {
    const int axis = s.type == ShapeType::Box ? k : 2;
    if (std::abs(d[axis]) < 1e-15) {
      if (std::abs(o[axis]) > s.half[axis]) return false;
      continue;
    }
    double t0 = (-s.half[axis] - o[axis]) / d[axis], t1 = (s.half[axis] - o[axis]) / d[axis];
    double sign = -1;
    if (t0 > t1) {
      std::swap(t0, t1);
      sign = 1;
    }
    if (t0 > t_enter) {
      t_enter = t0;
      enter_normal = Eigen::Vector3d::Zero();
      enter_normal[axis] = sign;
    }
    t_exit = std::min(t_exit, t1);
  }
  if (s.type == ShapeType::Cylinder) {
    const double a = d.x() * d.x() + d.y() * d.y(), r = s.half.x();
    const double b = o.x() * d.x() + o.y() * d.y(), c = o.x() * o.x() + o.y() * o.y() - r * r;
    if (a < 1e-15) {
      if (c > 0) return false;
    } else {
      const double disc = b * b - a * c;
      if (disc < 0) return false;
      const double root = std::sqrt(disc);
      const double t0 = (-b - root) / a, t1 = (-b + root) / a;
      if (t0 > t_enter) {
        t_enter = t0;
        const Eigen::Vector3d p = o + t0 * d;
        enter_normal = Eigen::Vector3d(p.x(), p.y(), 0).normalized();
      }
      t_exit = std::min(t_exit, t1);
    }
  }
  if (t_enter > t_exit || t_exit <= min_distance) return false;
  double t = t_enter;
  if (t <= min_distance) {
    // Starting inside the solid: its far side is what the ray meets (only shadow rays leaving a
    // surface do this, by min_distance).
    t = t_exit;
    enter_normal = -enter_normal;
  }
  if (t >= max_distance) return false;
  distance = t;
  normal = enter_normal;
  return true;
}

RayScene RayScene::within(const Eigen::Vector3d& point, double reach) const {
  RayScene out;
  out.skipped_ = skipped_;
  for (const Solid& s : solids_) {
    Eigen::Vector3d box = s.half;
    if (s.type == ShapeType::Cone) box.y() = box.x();  // the wider end's radius both ways
    const Eigen::Vector3d outside = ((s.shape_from_scene * point).cwiseAbs() - box).cwiseMax(0.0);
    if (outside.norm() <= reach) out.solids_.push_back(s);
  }
  return out;
}

std::optional<RayHit> RayScene::first_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                          double max_distance, double min_distance) const {
  std::optional<RayHit> best;
  double limit = max_distance;
  for (const Solid& s : solids_) {
    // Bounding sphere first: most solids are far from any one ray.
    const Eigen::Vector3d oc = s.centre - origin;
    const double along = oc.dot(direction);
    if (along + s.bound_radius < min_distance || along - s.bound_radius > limit) continue;
    if ((oc - along * direction).squaredNorm() > s.bound_radius * s.bound_radius) continue;
    double t;
    Eigen::Vector3d n;
    if (!intersect(s, origin, direction, min_distance, limit, t, n)) continue;
    limit = t;
    RayHit hit;
    hit.distance = t;
    hit.point = origin + t * direction;
    hit.normal = s.scene_from_shape_rotation * n;
    if (hit.normal.dot(direction) > 0) hit.normal = -hit.normal;
    hit.body = s.body;
    hit.material = s.material;
    best = hit;
  }
  return best;
}

bool RayScene::blocked(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_distance,
                       double min_distance) const {
  for (const Solid& s : solids_) {
    const Eigen::Vector3d oc = s.centre - origin;
    const double along = oc.dot(direction);
    if (along + s.bound_radius < min_distance || along - s.bound_radius > max_distance) continue;
    if ((oc - along * direction).squaredNorm() > s.bound_radius * s.bound_radius) continue;
    double t;
    Eigen::Vector3d n;
    if (intersect(s, origin, direction, min_distance, max_distance, t, n)) return true;
  }
  return false;
}

}  // namespace semtwin::render
