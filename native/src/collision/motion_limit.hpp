// Motion limiting: how far a straight joint-space move from one configuration towards another can go
// before two checked bodies touch. Conservative advancement: at each step a pair's distance d and a
// bound v on how fast any point of either body can approach the other (per unit of path, from the
// joints that move them relative to each other, the lengths of the links and the bodies' radii) give
// a step d / v that cannot bring them into contact, so nothing tunnels, however thin or fast.
#pragma once

#include <vector>

#include "collision/collision_world.hpp"

namespace semtwin {

struct MotionOptions {
  double clearance_mm = 0;     // stop this far from contact instead of at contact
  double tolerance_mm = 1e-3;  // a pair within clearance + tolerance has made contact
  bool quantise = true;        // snap the result onto the joints' step grids, towards the start
  int max_steps_per_pair = 100000;  // bound on distance queries per pair (stop there, conservatively)
  // A pair already in contact at the start may only come apart: the motion is refused unless the pair
  // separates before any point has moved this far (so a rig the mapping left interpenetrating can be
  // backed out, while a probe resting on the sample cannot be pushed into it).
  double escape_mm = 1.0;
};

struct MotionLimit {
  Configuration q;        // the furthest collision-free configuration along the way
  double fraction = 0;    // how far along, 0 (start) to 1 (target)
  bool reached = false;   // the whole motion is free
  int stopped_a = -1, stopped_b = -1;  // the pair that stopped it (body indices), -1 if none
  double distance_mm = 0;               // that pair's distance at q
  bool exhausted = false;  // stopped because a pair used up max_steps_per_pair, not at contact
  // Pairs colliding at the start (see MotionOptions::escape_mm).
  std::vector<std::pair<int, int>> start_collisions;
  int distance_queries = 0;
};

// Throws InvalidInput for a start or target that is not finite or outside the joint limits.
// Full-turn joints take the shorter way round.
MotionLimit limit_motion(const CollisionWorld& world, const Configuration& from, const Configuration& to,
                         const MotionOptions& options = {});

// Upper bound on the speed (mm per unit of path parameter) at which any point of body `a` can move
// relative to body `b`, or `b` relative to `a`, on the straight path from `from` to from + delta.
double approach_speed_bound(const CollisionWorld& world, int a, int b, const Configuration& from,
                            const Configuration& delta);

}  // namespace semtwin
