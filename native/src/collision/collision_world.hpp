// The collision world: every body of a set-up as exact solids (FCL primitives, meshes), posed by the
// kinematic tree. It answers, at a configuration, which bodies collide, how far apart pairs are and
// where their closest points lie, each moving body's clearance, proximity warnings, and distances
// between named frames, bodies or points. Lengths are mm, in the chamber frame.
//
// Pairs: a joint's two sides are never checked against each other, nor the pairs in the set-up's
// collision.allow list; every other pair of bodies with geometry is checked.
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "kinematics/kinematic_tree.hpp"
#include "setup/setup.hpp"

namespace semtwin {

struct ShapeGeometry;

// Distance between two bodies: closest points when apart; when they collide, distance 0 and a point
// of contact (both points the same) with FCL's penetration depth estimate.
struct PairDistance {
  int a = -1, b = -1;  // body indices (KinematicTree::body_names order)
  std::string body_a, body_b;
  double distance_mm = std::numeric_limits<double>::infinity();
  bool colliding = false;
  double depth_mm = 0;  // colliding only: FCL's penetration depth estimate where it gives one, else 0
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero(), point_b = Eigen::Vector3d::Zero();  // chamber, mm
};

struct ProximityWarning {
  PairDistance pair;
  double warning_distance_mm = 0;
};

// What a distance readout measures between: a named frame's origin, a body's solid, or a point.
struct MeasureTarget {
  enum class Kind { Point, Frame, Body };
  Kind kind = Kind::Point;
  std::string name;                                // frame or body name
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // Kind::Point: chamber, mm
};

struct Measurement {
  double distance_mm = 0;
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero(), point_b = Eigen::Vector3d::Zero();  // chamber, mm
  bool inside = false;  // a point lies inside a body, or two bodies collide (distance 0)
};

struct CollisionWorldOptions {
  // Against mesh files, truncated cones are circumscribing prisms whose corners stand out by at most
  // this much (against everything else they are exact).
  double frustum_tolerance_mm = 0.01;
};

class CollisionWorld {
 public:
  // Where every shape is at one configuration: the world's current state, or any other.
  struct State {
    Configuration q;
    std::vector<Eigen::Isometry3d> chamber_from_bodies;
    std::vector<Eigen::Isometry3d> chamber_from_shapes;  // flat, shape_begin_[body] ...
    std::vector<Eigen::AlignedBox3d> shape_boxes;       // world-aligned bounds of each shape
    std::vector<Eigen::AlignedBox3d> body_boxes;        // empty box for a body without shapes
  };

  // Builds the geometry (reading mesh files: InvalidInput naming the body and shape if one cannot be
  // read) and poses it at the joints' home values.
  explicit CollisionWorld(const Setup& setup, const CollisionWorldOptions& options = {});
  ~CollisionWorld();
  CollisionWorld(CollisionWorld&&) noexcept;
  CollisionWorld& operator=(CollisionWorld&&) noexcept;

  const KinematicTree& kinematics() const { return tree_; }
  const std::vector<std::string>& body_names() const { return tree_.body_names(); }
  int body_count() const { return static_cast<int>(tree_.body_names().size()); }
  int body_index(const std::string& name) const;  // InvalidInput for an unknown name
  int shape_count(int body) const { return shape_begin_[body + 1] - shape_begin_[body]; }

  // Pairs (a < b) that are checked, and those that are not with the reason.
  const std::vector<std::pair<int, int>>& checked_pairs() const { return checked_; }
  struct Exclusion {
    int a, b;
    std::string reason;
  };
  const std::vector<Exclusion>& excluded_pairs() const { return excluded_; }
  bool is_checked(int a, int b) const;
  double warning_distance(int a, int b) const;
  // Bodies carried by at least one movable joint.
  const std::vector<int>& moving_bodies() const { return moving_; }
  // Movable joints (configuration indices) between the chamber and a body, root first.
  const std::vector<int>& movable_joints_of(int body) const { return chain_movable_[body]; }

  // The current state. set_configuration checks the limits (InvalidInput for a NaN or out-of-range
  // value) before touching anything, so a bad configuration leaves the last valid state in place.
  const State& state() const { return state_; }
  const Configuration& configuration() const { return state_.q; }
  void set_configuration(const Configuration& q);
  State pose(const Configuration& q) const;  // validated like set_configuration

  // Queries, on the current state or a given one.
  std::vector<PairDistance> colliding_pairs(const State& s) const;
  std::vector<PairDistance> colliding_pairs() const { return colliding_pairs(state_); }
  // Any two bodies, checked or not. Bodies without geometry are infinitely far.
  PairDistance distance(int a, int b, const State& s) const;
  PairDistance distance(int a, int b) const { return distance(a, b, state_); }
  // Checked pairs closer than the threshold, nearest first.
  std::vector<PairDistance> distances_below(double threshold_mm, const State& s) const;
  std::vector<PairDistance> distances_below(double threshold_mm) const { return distances_below(threshold_mm, state_); }
  // The nearest checked partner of a body (b is the partner); distance infinite if it has none.
  PairDistance clearance(int body, const State& s) const;
  PairDistance clearance(int body) const { return clearance(body, state_); }
  // clearance() of every moving body, in moving_bodies() order.
  std::vector<PairDistance> clearances(const State& s) const;
  std::vector<PairDistance> clearances() const { return clearances(state_); }
  // Checked pairs closer than their warning distance (colliding pairs included), nearest first.
  std::vector<ProximityWarning> warnings(const State& s) const;
  std::vector<ProximityWarning> warnings() const { return warnings(state_); }

  // "frame:NAME", "body:NAME", or a bare name (a frame if one has it, else a body); InvalidInput
  // if there is no such frame or body.
  MeasureTarget target(const std::string& name) const;
  Measurement measure(const MeasureTarget& a, const MeasureTarget& b, const State& s) const;
  Measurement measure(const MeasureTarget& a, const MeasureTarget& b) const { return measure(a, b, state_); }

  // For the motion limiter: distance between two bodies with early exit. Returns a value >= the true
  // distance's lower bound `stop_above` as soon as the pair is known to be farther than that.
  double pair_distance(int a, int b, const State& s, double stop_above) const;
  // Lower bound of the distance between two bodies from their bounds (0 if they overlap).
  double box_distance(int a, int b, const State& s) const;
  // Radius about the body's origin that holds all of its geometry.
  double body_radius(int body) const { return body_radius_[body]; }
  // Joint chain of a body as (setup joint, configuration index or -1), root first.
  struct ChainLink {
    int joint;            // index in the set-up's joints (parents first)
    double offset_mm;     // |translation| of parent_from_joint
    int value_index;      // configuration index, -1 for a fixed joint
    bool revolute;
  };
  const std::vector<ChainLink>& chain(int body) const { return chain_[body]; }

 private:
  PairDistance shape_pair_distance(int shape_a, int shape_b, const State& s) const;
  bool uses_gjk(int shape_a, int shape_b) const;  // pairs with a truncated cone and no mesh file
  bool shapes_collide(int shape_a, int shape_b, const State& s, Eigen::Vector3d& point, double& depth) const;
  PairDistance body_distance(int a, int b, const State& s, double stop_above, bool exact_points = true) const;
  // Distance from a point to one shape (0 inside it) and the shape's nearest point.
  double point_shape_distance(const Eigen::Vector3d& p, int shape, const State& s, Eigen::Vector3d& closest) const;
  void fill_names(PairDistance& d) const;

  KinematicTree tree_;
  std::vector<ShapeGeometry> shapes_;
  std::vector<int> shape_begin_;  // shapes of body i: [shape_begin_[i], shape_begin_[i + 1])
  std::vector<double> body_radius_;
  std::vector<std::pair<int, int>> checked_;
  std::vector<Exclusion> excluded_;
  std::vector<std::vector<char>> checked_matrix_;
  std::vector<std::vector<double>> warning_matrix_;
  std::vector<int> moving_;
  std::vector<std::vector<int>> chain_movable_;
  std::vector<std::vector<ChainLink>> chain_;
  std::vector<Frame> frames_;
  State state_;
};

}  // namespace semtwin
