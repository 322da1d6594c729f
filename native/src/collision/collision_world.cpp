#include "collision/collision_world.hpp"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <fcl/geometry/shape/sphere.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "collision/shape_geometry.hpp"
#include "core/error.hpp"

namespace semtwin {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// FCL's libccd-based GJK returns wrong distances for some box-box and cone-box poses in 0.7 (off by
// tenths of a millimetre, see the tests); its own GJK ("independent") gets them right.
fcl::DistanceRequest<double> distance_request() {
  fcl::DistanceRequest<double> r(true);
  r.gjk_solver_type = fcl::GST_INDEP;
  r.distance_tolerance = 1e-10;  // GJK's stopping threshold, mm: curved shapes converge to ~this
  return r;
}

fcl::CollisionRequest<double> collision_request() {
  fcl::CollisionRequest<double> r(1, true);
  r.gjk_solver_type = fcl::GST_INDEP;
  return r;
}

Eigen::AlignedBox3d transformed_box(const Eigen::AlignedBox3d& box, const Eigen::Isometry3d& t) {
  const Eigen::Vector3d centre = t * box.center();
  const Eigen::Vector3d half = t.linear().cwiseAbs() * (box.sizes() / 2);
  return Eigen::AlignedBox3d(centre - half, centre + half);
}

double gap(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  if (a.isEmpty() || b.isEmpty()) return kInf;
  const Eigen::Vector3d g = (b.min() - a.max()).cwiseMax(a.min() - b.max()).cwiseMax(0.0);
  return g.norm();
}

std::pair<int, int> ordered(int a, int b) { return a < b ? std::make_pair(a, b) : std::make_pair(b, a); }

}  // namespace

CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;
CollisionWorld& CollisionWorld::operator=(CollisionWorld&&) noexcept = default;

CollisionWorld::CollisionWorld(const Setup& setup, const CollisionWorldOptions& options)
    : tree_(setup), frames_(setup.frames) {
  const int n = body_count();
  shape_begin_.push_back(0);
  for (int i = 0; i < n; ++i) {
    const Body& body = *setup.find_body(body_names()[i]);
    double radius = 0;
    for (std::size_t k = 0; k < body.shapes.size(); ++k) {
      try {
        shapes_.push_back(make_shape_geometry(body.shapes[k], options.frustum_tolerance_mm));
      } catch (const InvalidInput& e) {
        throw InvalidInput("body '" + body.name + "', shape " + std::to_string(k) + ": " + e.what());
      }
      const ShapeGeometry& g = shapes_.back();
      radius = std::max(radius, g.body_from_shape.translation().norm() + g.bounding_radius);
    }
    body_radius_.push_back(radius);
    shape_begin_.push_back(static_cast<int>(shapes_.size()));
  }

  // Each body's chain of joints from the chamber (the set-up's joints come parents first).
  chain_.assign(n, {});
  chain_movable_.assign(n, {});
  for (std::size_t j = 0; j < setup.joints.size(); ++j) {
    const Joint& joint = setup.joints[j];
    const int parent = body_index(joint.parent), child = body_index(joint.child);
    chain_[child] = chain_[parent];
    chain_movable_[child] = chain_movable_[parent];
    const int value = joint.movable() ? tree_.joint_index(joint.name) : -1;
    chain_[child].push_back({static_cast<int>(j), joint.parent_from_joint.translation().norm(), value,
                             joint.type == JointType::Revolute});
    if (value >= 0) chain_movable_[child].push_back(value);
  }
  for (int i = 0; i < n; ++i)
    if (!chain_movable_[i].empty()) moving_.push_back(i);

  // Which pairs are checked.
  std::map<std::pair<int, int>, std::string> reasons;
  for (const Joint& joint : setup.joints)
    reasons.emplace(ordered(body_index(joint.parent), body_index(joint.child)),
                    "joint '" + joint.name + "' joins them");
  for (const BodyPair& p : setup.collision.allowed)
    reasons.emplace(ordered(body_index(p.a), body_index(p.b)),
                    p.reason.empty() ? std::string("allowed by the set-up") : p.reason);
  checked_matrix_.assign(n, std::vector<char>(n, 0));
  warning_matrix_.assign(n, std::vector<double>(n, setup.collision.warning_distance_mm));
  for (const BodyPair& p : setup.collision.warnings) {
    const int a = body_index(p.a), b = body_index(p.b);
    warning_matrix_[a][b] = warning_matrix_[b][a] = p.distance_mm;
  }
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      auto it = reasons.find({a, b});
      if (it != reasons.end()) {
        excluded_.push_back({a, b, it->second});
      } else if (shape_count(a) > 0 && shape_count(b) > 0) {
        checked_.emplace_back(a, b);
        checked_matrix_[a][b] = checked_matrix_[b][a] = 1;
      }
    }
  state_ = pose(tree_.home());
}

int CollisionWorld::body_index(const std::string& name) const {
  for (int i = 0; i < body_count(); ++i)
    if (body_names()[i] == name) return i;
  throw InvalidInput("no body named '" + name + "'");
}

bool CollisionWorld::is_checked(int a, int b) const { return checked_matrix_.at(a).at(b) != 0; }

double CollisionWorld::warning_distance(int a, int b) const { return warning_matrix_.at(a).at(b); }

CollisionWorld::State CollisionWorld::pose(const Configuration& q) const {
  tree_.check_limits(q);
  State s;
  s.q = tree_.wrapped(q);
  s.chamber_from_bodies = tree_.chamber_from_bodies(s.q);
  s.chamber_from_shapes.resize(shapes_.size());
  s.shape_boxes.resize(shapes_.size());
  s.body_boxes.assign(body_count(), Eigen::AlignedBox3d());
  for (int b = 0; b < body_count(); ++b) {
    s.body_boxes[b].setEmpty();
    for (int k = shape_begin_[b]; k < shape_begin_[b + 1]; ++k) {
      s.chamber_from_shapes[k] = s.chamber_from_bodies[b] * shapes_[k].body_from_shape;
      s.shape_boxes[k] = transformed_box(shapes_[k].local_box, s.chamber_from_shapes[k]);
      s.body_boxes[b].extend(s.shape_boxes[k]);
    }
  }
  return s;
}

void CollisionWorld::set_configuration(const Configuration& q) { state_ = pose(q); }

void CollisionWorld::fill_names(PairDistance& d) const {
  d.body_a = body_names()[d.a];
  d.body_b = body_names()[d.b];
}

double CollisionWorld::box_distance(int a, int b, const State& s) const {
  return gap(s.body_boxes[a], s.body_boxes[b]);
}

// Distance of two shapes. FCL 0.7 reports the closest points of a (shape, mesh) pair in the wrong
// frame, and those of a (mesh, sphere) pair in the mesh's and the sphere's own frames; so the mesh
// always goes first, and for a sphere the mesh's point is taken in whichever frame puts it the
// distance plus the radius from the sphere's centre, and the sphere's point on the line to it.
bool CollisionWorld::uses_gjk(int shape_a, int shape_b) const {
  const ShapeGeometry& a = shapes_[shape_a];
  const ShapeGeometry& b = shapes_[shape_b];
  return (a.frustum || b.frustum) && !a.is_mesh && !b.is_mesh;
}

PairDistance CollisionWorld::shape_pair_distance(int shape_a, int shape_b, const State& s) const {
  if (uses_gjk(shape_a, shape_b)) {
    ConvexSolid a = shapes_[shape_a].solid, b = shapes_[shape_b].solid;
    a.chamber_from_solid = s.chamber_from_shapes[shape_a];
    b.chamber_from_solid = s.chamber_from_shapes[shape_b];
    const GjkResult g = gjk_distance(a, b);
    PairDistance d;
    d.colliding = g.intersecting;
    d.distance_mm = g.distance;
    d.point_a = g.point_a;
    d.point_b = g.point_b;
    return d;
  }
  const bool swap = shapes_[shape_b].bvh && !shapes_[shape_a].bvh;
  const int first = swap ? shape_b : shape_a, second = swap ? shape_a : shape_b;
  const ShapeGeometry& g1 = shapes_[first];
  const ShapeGeometry& g2 = shapes_[second];
  const fcl::Transform3<double> t1(s.chamber_from_shapes[first].matrix());
  const fcl::Transform3<double> t2(s.chamber_from_shapes[second].matrix());
  PairDistance d;
  fcl::DistanceResult<double> result;
  fcl::distance(g1.geometry.get(), t1, g2.geometry.get(), t2, distance_request(), result);
  Eigen::Vector3d p1 = result.nearest_points[0], p2 = result.nearest_points[1];
  d.distance_mm = std::max(0.0, result.min_distance);
  if (result.min_distance <= 1e-12) {  // FCL gives -1, or 0 for a sphere cutting a mesh
    fcl::CollisionResult<double> hit;
    fcl::collide(g1.geometry.get(), t1, g2.geometry.get(), t2, collision_request(), hit);
    if (hit.isCollision()) {
      d.distance_mm = 0;
      d.colliding = true;
      if (hit.numContacts() > 0) {
        p1 = p2 = hit.getContact(0).pos;
        d.depth_mm = std::max(0.0, hit.getContact(0).penetration_depth);
      }
    }
  }
  if (!d.colliding && g1.bvh && g2.type == ShapeType::Sphere) {
    const Eigen::Vector3d centre = t2.translation();
    const double reach = d.distance_mm + g2.sphere_radius;
    const Eigen::Vector3d as_local = t1 * p1;
    if (std::abs((as_local - centre).norm() - reach) < std::abs((p1 - centre).norm() - reach)) p1 = as_local;
    p2 = centre + g2.sphere_radius * (p1 - centre).normalized();
  }
  d.point_a = swap ? p2 : p1;
  d.point_b = swap ? p1 : p2;
  return d;
}

double CollisionWorld::point_shape_distance(const Eigen::Vector3d& p, int shape, const State& s,
                                            Eigen::Vector3d& closest) const {
  constexpr double kProbe = 1e-6;  // a point is a tiny sphere, its radius added back
  static const fcl::Sphere<double> probe(kProbe);
  fcl::Transform3<double> at = fcl::Transform3<double>::Identity();
  at.translation() = p;
  if (shapes_[shape].frustum) {
    ConvexSolid solid = shapes_[shape].solid, point;
    solid.chamber_from_solid = s.chamber_from_shapes[shape];
    point.kind = ConvexSolid::Kind::Sphere;  // of radius 0
    point.chamber_from_solid = Eigen::Translation3d(p) * Eigen::Isometry3d::Identity();
    const GjkResult g = gjk_distance(point, solid);
    closest = g.intersecting ? p : g.point_b;
    return g.distance;
  }
  const fcl::Transform3<double> pose(s.chamber_from_shapes[shape].matrix());
  const bool mesh = shapes_[shape].bvh;
  const fcl::CollisionGeometry<double>* g = shapes_[shape].geometry.get();
  fcl::DistanceResult<double> result;
  if (mesh) fcl::distance(g, pose, &probe, at, distance_request(), result);
  else fcl::distance(&probe, at, g, pose, distance_request(), result);
  if (result.min_distance <= 1e-12) {  // inside (or on) a solid; a mesh only counts if it is cut
    fcl::CollisionResult<double> hit;
    if (mesh) fcl::collide(g, pose, &probe, at, collision_request(), hit);
    else fcl::collide(&probe, at, g, pose, collision_request(), hit);
    if (hit.isCollision()) {
      closest = p;
      return 0;
    }
  }
  const double d = std::max(0.0, result.min_distance) + kProbe;
  closest = result.nearest_points[mesh ? 0 : 1];
  // See shape_pair_distance: a mesh's point against a sphere may come in the mesh's frame.
  if (mesh && std::abs((pose * closest - p).norm() - d) < std::abs((closest - p).norm() - d)) closest = pose * closest;
  return d;
}

PairDistance CollisionWorld::body_distance(int a, int b, const State& s, double stop_above, bool exact_points) const {
  PairDistance best;
  best.a = a;
  best.b = b;
  best.distance_mm = kInf;
  // Nearest shape pairs first, so that the bound prunes the rest.
  std::vector<std::pair<double, std::pair<int, int>>> candidates;
  for (int i = shape_begin_[a]; i < shape_begin_[a + 1]; ++i)
    for (int k = shape_begin_[b]; k < shape_begin_[b + 1]; ++k) {
      const double lower = gap(s.shape_boxes[i], s.shape_boxes[k]);
      if (lower <= stop_above) candidates.push_back({lower, {i, k}});
    }
  std::sort(candidates.begin(), candidates.end());
  std::pair<int, int> nearest{-1, -1};
  for (const auto& [lower, shapes] : candidates) {
    if (lower >= best.distance_mm) break;
    PairDistance d = shape_pair_distance(shapes.first, shapes.second, s);
    if (d.distance_mm < best.distance_mm || (d.colliding && !best.colliding)) {
      best.distance_mm = d.distance_mm;
      best.colliding = d.colliding;
      best.depth_mm = d.depth_mm;
      best.point_a = d.point_a;
      best.point_b = d.point_b;
      nearest = shapes;
    }
    if (best.colliding) break;
  }
  // FCL's GJK gets the distance right but may slide one closest point along its surface (seen: a
  // cylinder's point off by 0.25 mm against the column's prism). Each point is checked by how far
  // the other shape is from it, and a wrong one replaced by the other shape's point nearest the
  // right one.
  if (exact_points && nearest.first >= 0 && !best.colliding && best.distance_mm > 0) {
    const double tolerance = 1e-6 * std::max(1.0, best.distance_mm);
    Eigen::Vector3d on_b, on_a;
    const double from_a = point_shape_distance(best.point_a, nearest.second, s, on_b);
    const double from_b = point_shape_distance(best.point_b, nearest.first, s, on_a);
    const bool a_good = std::abs(from_a - best.distance_mm) <= tolerance;
    const bool b_good = std::abs(from_b - best.distance_mm) <= tolerance;
    if (a_good && !b_good) best.point_b = on_b;
    if (b_good && !a_good) best.point_a = on_a;
  }
  return best;
}

double CollisionWorld::pair_distance(int a, int b, const State& s, double stop_above) const {
  const PairDistance d = body_distance(a, b, s, stop_above, false);
  if (d.distance_mm < kInf) return d.distance_mm;
  // Every shape pair was pruned: the nearest bound is a lower bound above stop_above.
  double bound = kInf;
  for (int i = shape_begin_[a]; i < shape_begin_[a + 1]; ++i)
    for (int k = shape_begin_[b]; k < shape_begin_[b + 1]; ++k) bound = std::min(bound, gap(s.shape_boxes[i], s.shape_boxes[k]));
  return bound;
}

bool CollisionWorld::shapes_collide(int i, int k, const State& s, Eigen::Vector3d& point, double& depth) const {
  depth = 0;
  if (uses_gjk(i, k)) {
    const PairDistance d = shape_pair_distance(i, k, s);
    point = d.point_a;
    return d.colliding;
  }
  const bool swap = shapes_[k].bvh && !shapes_[i].bvh;
  const int first = swap ? k : i, second = swap ? i : k;
  fcl::CollisionResult<double> hit;
  fcl::collide(shapes_[first].geometry.get(), fcl::Transform3<double>(s.chamber_from_shapes[first].matrix()),
               shapes_[second].geometry.get(), fcl::Transform3<double>(s.chamber_from_shapes[second].matrix()),
               collision_request(), hit);
  if (!hit.isCollision()) return false;
  point = s.chamber_from_shapes[first].translation();
  if (hit.numContacts() > 0) {
    point = hit.getContact(0).pos;
    depth = std::max(0.0, hit.getContact(0).penetration_depth);
  }
  return true;
}

std::vector<PairDistance> CollisionWorld::colliding_pairs(const State& s) const {
  std::vector<PairDistance> out;
  for (const auto& [a, b] : checked_) {
    if (box_distance(a, b, s) > 0) continue;
    bool found = false;
    for (int i = shape_begin_[a]; i < shape_begin_[a + 1] && !found; ++i)
      for (int k = shape_begin_[b]; k < shape_begin_[b + 1] && !found; ++k) {
        if (gap(s.shape_boxes[i], s.shape_boxes[k]) > 0) continue;
        PairDistance d;
        if (!shapes_collide(i, k, s, d.point_a, d.depth_mm)) continue;
        d.a = a;
        d.b = b;
        d.distance_mm = 0;
        d.colliding = true;
        d.point_b = d.point_a;
        fill_names(d);
        out.push_back(d);
        found = true;
      }
  }
  return out;
}

PairDistance CollisionWorld::distance(int a, int b, const State& s) const {
  if (a < 0 || b < 0 || a >= body_count() || b >= body_count()) throw InvalidInput("body index out of range");
  if (a == b) throw InvalidInput("a body's distance to itself is not defined ('" + body_names()[a] + "')");
  PairDistance d = body_distance(a, b, s, kInf);
  fill_names(d);
  return d;
}

std::vector<PairDistance> CollisionWorld::distances_below(double threshold_mm, const State& s) const {
  if (std::isnan(threshold_mm)) throw InvalidInput("the distance threshold is not a number");
  std::vector<PairDistance> out;
  for (const auto& [a, b] : checked_) {
    if (box_distance(a, b, s) > threshold_mm) continue;
    PairDistance d = body_distance(a, b, s, threshold_mm);
    if (d.distance_mm < threshold_mm || d.colliding) {
      fill_names(d);
      out.push_back(d);
    }
  }
  std::sort(out.begin(), out.end(), [](const PairDistance& x, const PairDistance& y) { return x.distance_mm < y.distance_mm; });
  return out;
}

PairDistance CollisionWorld::clearance(int body, const State& s) const {
  if (body < 0 || body >= body_count()) throw InvalidInput("body index out of range");
  std::vector<std::pair<double, int>> partners;
  for (int other = 0; other < body_count(); ++other)
    if (other != body && checked_matrix_[body][other]) partners.push_back({box_distance(body, other, s), other});
  std::sort(partners.begin(), partners.end());
  PairDistance best;
  best.a = body;
  best.body_a = body_names()[body];
  for (const auto& [lower, other] : partners) {
    if (lower >= best.distance_mm) break;
    PairDistance d = body_distance(body, other, s, best.distance_mm);
    if (d.distance_mm < best.distance_mm) best = d;
    if (best.colliding) break;
  }
  if (best.b >= 0) fill_names(best);
  return best;
}

// All moving bodies at once: each pair is measured at most once, nearest bounds first, and only while
// it could still be the nearest partner of one of its two bodies.
std::vector<PairDistance> CollisionWorld::clearances(const State& s) const {
  std::vector<PairDistance> best(body_count());
  std::vector<char> moving(body_count(), 0);
  for (int b : moving_) moving[b] = 1;
  std::vector<std::pair<double, std::pair<int, int>>> pairs;
  for (const auto& [a, b] : checked_)
    if (moving[a] || moving[b]) pairs.push_back({box_distance(a, b, s), {a, b}});
  std::sort(pairs.begin(), pairs.end());
  auto bound_of = [&](int body) { return moving[body] ? best[body].distance_mm : -1.0; };
  for (const auto& [lower, ab] : pairs) {
    const auto [a, b] = ab;
    const double needed = std::max(bound_of(a), bound_of(b));
    if (lower >= needed) continue;
    const PairDistance d = body_distance(a, b, s, needed);
    if (d.distance_mm == kInf) continue;
    if (moving[a] && (d.distance_mm < best[a].distance_mm || best[a].b < 0)) best[a] = d;
    if (moving[b] && (d.distance_mm < best[b].distance_mm || best[b].b < 0)) {
      best[b] = d;
      std::swap(best[b].a, best[b].b);
      std::swap(best[b].point_a, best[b].point_b);
    }
  }
  std::vector<PairDistance> out;
  for (int body : moving_) {
    PairDistance d = best[body];
    d.a = body;
    if (d.b >= 0) fill_names(d);
    else d.body_a = body_names()[body];
    out.push_back(d);
  }
  return out;
}

std::vector<ProximityWarning> CollisionWorld::warnings(const State& s) const {
  std::vector<ProximityWarning> out;
  for (const auto& [a, b] : checked_) {
    const double limit = warning_matrix_[a][b];
    if (box_distance(a, b, s) > limit) continue;
    PairDistance d = body_distance(a, b, s, limit);
    if (d.distance_mm < limit || d.colliding) {
      fill_names(d);
      out.push_back({d, limit});
    }
  }
  std::sort(out.begin(), out.end(), [](const ProximityWarning& x, const ProximityWarning& y) {
    return x.pair.distance_mm < y.pair.distance_mm;
  });
  return out;
}

MeasureTarget CollisionWorld::target(const std::string& name) const {
  MeasureTarget t;
  auto frame_named = [&](const std::string& n) {
    for (const Frame& f : frames_)
      if (f.name == n) return true;
    return false;
  };
  auto body_named = [&](const std::string& n) {
    for (const std::string& b : body_names())
      if (b == n) return true;
    return false;
  };
  if (name.rfind("frame:", 0) == 0) {
    t.kind = MeasureTarget::Kind::Frame;
    t.name = name.substr(6);
    if (!frame_named(t.name)) throw InvalidInput("no frame named '" + t.name + "'");
  } else if (name.rfind("body:", 0) == 0) {
    t.kind = MeasureTarget::Kind::Body;
    t.name = name.substr(5);
    if (!body_named(t.name)) throw InvalidInput("no body named '" + t.name + "'");
  } else if (frame_named(name)) {
    t.kind = MeasureTarget::Kind::Frame;
    t.name = name;
  } else if (body_named(name)) {
    t.kind = MeasureTarget::Kind::Body;
    t.name = name;
  } else {
    throw InvalidInput("'" + name + "' names neither a frame nor a body");
  }
  return t;
}

Measurement CollisionWorld::measure(const MeasureTarget& a, const MeasureTarget& b, const State& s) const {
  auto point_of = [&](const MeasureTarget& t) -> Eigen::Vector3d {
    if (t.kind == MeasureTarget::Kind::Point) {
      if (!t.point.allFinite()) throw InvalidInput("a measured point has a non-finite coordinate");
      return t.point;
    }
    for (const Frame& f : frames_)
      if (f.name == t.name) return s.chamber_from_bodies[body_index(f.body)] * f.body_from_frame.translation();
    throw InvalidInput("no frame named '" + t.name + "'");
  };
  Measurement m;
  const bool body_a = a.kind == MeasureTarget::Kind::Body, body_b = b.kind == MeasureTarget::Kind::Body;
  if (body_a && body_b) {
    const PairDistance d = distance(body_index(a.name), body_index(b.name), s);
    m.distance_mm = d.distance_mm;
    m.point_a = d.point_a;
    m.point_b = d.point_b;
    m.inside = d.colliding;
    return m;
  }
  if (!body_a && !body_b) {
    m.point_a = point_of(a);
    m.point_b = point_of(b);
    m.distance_mm = (m.point_a - m.point_b).norm();
    return m;
  }
  // A point against a body: the nearest of its shapes.
  const MeasureTarget& body_target = body_a ? a : b;
  const Eigen::Vector3d p = point_of(body_a ? b : a);
  const int body = body_index(body_target.name);
  double best = kInf;
  Eigen::Vector3d closest = p;
  for (int k = shape_begin_[body]; k < shape_begin_[body + 1]; ++k) {
    Eigen::Vector3d on_shape;
    const double d = point_shape_distance(p, k, s, on_shape);
    if (d < best) {
      best = d;
      closest = on_shape;
    }
    if (d == 0) {
      m.inside = true;
      break;
    }
  }
  m.distance_mm = best;
  m.point_a = body_a ? closest : p;
  m.point_b = body_a ? p : closest;
  return m;
}

}  // namespace semtwin
