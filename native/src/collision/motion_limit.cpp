#include "collision/motion_limit.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace semtwin {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

// The joint motion from `from` to `to`, the shorter way round for full-turn joints.
Configuration path_delta(const KinematicTree& tree, const Configuration& from, const Configuration& to) {
  Configuration delta = to - from;
  for (int i = 0; i < tree.dof(); ++i)
    if (tree.joint(i).wraps) {
      delta[i] = std::fmod(delta[i], 360.0);
      if (delta[i] > 180.0) delta[i] -= 360.0;
      if (delta[i] < -180.0) delta[i] += 360.0;
    }
  return delta;
}

// Sum over the links of `chain` after position `first` of how far each can carry the body's origin
// from the joint before it: link offsets, and prismatic travel at its largest along the path.
double reach_after(const std::vector<CollisionWorld::ChainLink>& chain, std::size_t first, const Configuration& from,
                   const Configuration& delta) {
  double reach = 0;
  for (std::size_t k = first + 1; k < chain.size(); ++k) {
    reach += chain[k].offset_mm;
    const int v = chain[k].value_index;
    if (v >= 0 && !chain[k].revolute) reach += std::max(std::abs(from[v]), std::abs(from[v] + delta[v]));
  }
  return reach;
}

// Snaps each joint onto its step grid, rounding towards the start of the motion.
Configuration snapped_towards(const KinematicTree& tree, const Configuration& q, const Configuration& delta) {
  Configuration out = q;
  for (int i = 0; i < tree.dof(); ++i) {
    const Joint& j = tree.joint(i);
    const double k = (q[i] - j.lower) / j.step;
    const double steps = delta[i] > 0 ? std::floor(k + 1e-9) : delta[i] < 0 ? std::ceil(k - 1e-9) : std::round(k);
    const double top = std::floor((j.upper - j.lower) / j.step + 1e-9);
    out[i] = j.lower + std::clamp(steps, j.wraps ? -1e300 : 0.0, j.wraps ? 1e300 : top) * j.step;
  }
  return out;
}

}  // namespace

double approach_speed_bound(const CollisionWorld& world, int a, int b, const Configuration& from,
                            const Configuration& delta) {
  const auto& chain_a = world.chain(a);
  const auto& chain_b = world.chain(b);
  // Joints the two share move them together and cannot change their distance.
  std::size_t shared = 0;
  while (shared < chain_a.size() && shared < chain_b.size() && chain_a[shared].joint == chain_b[shared].joint) ++shared;
  double speed = 0;
  for (int side = 0; side < 2; ++side) {
    const auto& chain = side == 0 ? chain_a : chain_b;
    const double radius = world.body_radius(side == 0 ? a : b);
    for (std::size_t k = shared; k < chain.size(); ++k) {
      const int v = chain[k].value_index;
      if (v < 0 || delta[v] == 0) continue;
      if (chain[k].revolute) speed += std::abs(delta[v]) * kDegToRad * (reach_after(chain, k, from, delta) + radius);
      else speed += std::abs(delta[v]);
    }
  }
  return speed;
}

namespace {

// The straight path in joint space from `from`, the shorter way round for full-turn joints.
struct StraightPath {
  const KinematicTree& tree;
  const Configuration& from;
  Configuration delta;
  Configuration at(double s) const { return tree.wrapped(from + s * delta); }
};

// A pair that moves relative to the other along the path.
struct MovingPair {
  double first_bound;  // no contact before this fraction of the path
  int a, b;
  double speed;        // bound on how fast (mm per whole path) they can approach
  double clearance, tolerance;
  bool colliding;      // at the start
};

bool collided_at_start(const MotionLimit& out, int a, int b) {
  return std::find(out.start_collisions.begin(), out.start_collisions.end(), std::make_pair(a, b)) !=
         out.start_collisions.end();
}

// The pairs that move relative to each other, most urgent first (smallest time-to-contact bound).
std::vector<MovingPair> moving_pairs(const CollisionWorld& world, const StraightPath& path,
                                     const CollisionWorld::State& start, const MotionOptions& options,
                                     const MotionLimit& out) {
  std::vector<MovingPair> pairs;
  for (const auto& [a, b] : world.checked_pairs()) {
    const double speed = approach_speed_bound(world, a, b, path.from, path.delta);
    if (speed <= 0) continue;
    const double box = world.box_distance(a, b, start);
    MovingPair c{0, a, b, speed, options.clearance_mm, options.tolerance_mm, collided_at_start(out, a, b)};
    // A pair that starts inside the clearance (but apart) may still move apart: for it only contact
    // counts, with a tolerance below its starting distance.
    if (!c.colliding && box <= options.clearance_mm + options.tolerance_mm) {
      const double d0 = world.pair_distance(a, b, start, options.clearance_mm + options.tolerance_mm);
      if (d0 <= options.clearance_mm + options.tolerance_mm) {
        c.clearance = 0;
        c.tolerance = std::min(options.tolerance_mm, d0 / 2);
      }
    }
    c.first_bound = c.colliding ? 0 : std::max(0.0, box - c.clearance) / speed;
    pairs.push_back(c);
  }
  std::sort(pairs.begin(), pairs.end(), [](const MovingPair& x, const MovingPair& y) { return x.first_bound < y.first_bound; });
  return pairs;
}

// How far along the path is known to be free so far, and which pair stops it there.
struct PathLimit {
  MotionLimit& out;
  double best = 1.0;  // the furthest point along the path known to be free for every pair so far
  double stop_distance = 0;
  void stop(const MovingPair& c, double s, double d, bool exhausted) {
    best = s;
    stop_distance = d;
    out.stopped_a = c.a;
    out.stopped_b = c.b;
    out.exhausted = exhausted;
  }
};

// One pair walked along the path up to limit.best, which it lowers where it meets. A pair in
// contact at the start may only come apart: walked in steps that move no point by more than a
// hundredth of the escape allowance, the motion refused if the pair is not apart within the
// allowance (or by the end), else carried on from where it came apart.
void limit_pair(const CollisionWorld& world, MovingPair c, const StraightPath& path,
                const CollisionWorld::State& start, const MotionOptions& options, PathLimit& limit) {
  MotionLimit& out = limit.out;
  double s = 0;
  if (c.colliding) {
    const double step = options.escape_mm / 100 / c.speed;
    const double give_up = std::min(limit.best, options.escape_mm / c.speed);
    double d = 0;
    while (d <= 0 && s < give_up) {
      s = std::min(s + step, give_up);
      d = world.pair_distance(c.a, c.b, world.pose(path.at(s)), options.tolerance_mm);
      ++out.distance_queries;
    }
    if (d <= 0) {
      limit.stop(c, 0, 0, false);
      return;
    }
    c.clearance = 0;
    c.tolerance = std::min(options.tolerance_mm, d / 2);
  }
  int steps = 0;
  while (s < limit.best) {
    const CollisionWorld::State state = s == 0 ? start : world.pose(path.at(s));
    // A cheap bound first: if the boxes are far enough apart the pair cannot meet before `best`.
    const double room = world.box_distance(c.a, c.b, state) - c.clearance;
    if (room > 0 && s + room / c.speed >= limit.best) break;
    const double bound = c.clearance + c.speed * (limit.best - s);
    const double d = world.pair_distance(c.a, c.b, state, bound);
    ++out.distance_queries;
    const double free = d - c.clearance;
    if (free <= c.tolerance) {
      limit.stop(c, s, d, false);
      break;
    }
    if (++steps >= options.max_steps_per_pair) {
      limit.stop(c, s, d, true);
      break;
    }
    s += (free - c.tolerance / 2) / c.speed;  // leaves at least half the tolerance: never lands on contact
  }
}

// The snapped configuration leaves the straight path by less than a step: checked, and fallen back
// towards the start until a snapped configuration is free.
void quantise_limit(const CollisionWorld& world, const StraightPath& path, double best, MotionLimit& out) {
  const KinematicTree& tree = path.tree;
  for (double s = best;; s /= 2) {
    const Configuration q = tree.wrapped(snapped_towards(tree, s == best ? out.q : path.at(s), path.delta));
    bool free = true;
    for (const PairDistance& d : world.colliding_pairs(world.pose(q)))
      free = free && collided_at_start(out, d.a, d.b);
    if (free) {
      out.q = q;
      if (s != best) out.fraction = s;
      break;
    }
    if (s < 1e-9) {
      out.q = tree.wrapped(path.from);
      out.fraction = 0;
      break;
    }
  }
}

}  // namespace

MotionLimit limit_motion(const CollisionWorld& world, const Configuration& from, const Configuration& to,
                         const MotionOptions& options) {
  const KinematicTree& tree = world.kinematics();
  tree.check_limits(from);
  tree.check_limits(to);
  if (!(options.tolerance_mm > 0) || !(options.clearance_mm >= 0) || !(options.escape_mm > 0))
    throw InvalidInput("motion limiting needs a positive tolerance and escape allowance, and a clearance >= 0");
  const StraightPath path{tree, from, path_delta(tree, from, to)};

  MotionLimit out;
  const CollisionWorld::State start = world.pose(from);
  for (const PairDistance& d : world.colliding_pairs(start)) out.start_collisions.emplace_back(d.a, d.b);
  PathLimit limit{out};
  for (const MovingPair& c : moving_pairs(world, path, start, options, out)) {
    if (c.first_bound >= limit.best) break;  // sorted: no later pair can stop the motion sooner
    limit_pair(world, c, path, start, options, limit);
  }
  out.fraction = limit.best;
  out.reached = out.stopped_a < 0;
  out.distance_mm = limit.stop_distance;
  out.q = out.reached ? tree.wrapped(to) : path.at(limit.best);
  if (options.quantise) quantise_limit(world, path, limit.best, out);
  return out;
}

}  // namespace semtwin
