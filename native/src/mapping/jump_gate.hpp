// A sudden jump of the marker between frames is more often a wrong pose than a real move: it is
// accepted only once `confirmations` frames in a row agree on it (within a third of the limits).
#pragma once

#include <optional>

#include <Eigen/Geometry>

#include "geometry/pose.hpp"

namespace semtwin::mapping {

struct JumpLimits {  // no defaults here: MapperOptions holds them
  double max_mm;
  double max_deg;
  int confirmations;
};

class JumpGate {
 public:
  struct Verdict {
    bool accepted;
    double jump_mm, jump_deg;  // from the last good frame
  };
  // `last` and `now`: chamber_from_marker at the last good configuration and at this frame's.
  // `measured`: a frame has been mapped since the start (the first one is never a jump). An
  // accepted frame clears the votes; a held one counts towards its candidate.
  Verdict check(const Eigen::Isometry3d& last, const Eigen::Isometry3d& now, bool measured, const JumpLimits& limits);
  void reset();

 private:
  std::optional<geometry::Pose> candidate_;  // the last jump's destination, chamber_from_marker
  int votes_ = 0;
};

}  // namespace semtwin::mapping
