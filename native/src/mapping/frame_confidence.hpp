// Whether a mapped frame is trusted: each figure past its limit is a doubt, and a frame with any
// doubt is reported low-confidence with them as its message.
#pragma once

#include <string>
#include <vector>

namespace semtwin::mapping {

struct ConfidenceLimits {  // no defaults here: MapperOptions holds them
  int inliers;             // fewer is a doubt
  double rms_px;           // more is a doubt, and so on
  double sigma_mm;
  double ik_error_mm;
};

struct FrameFigures {
  int inliers;
  double rms_px;                         // reprojection RMS of the measured pose
  double sigma_mm;                       // largest standard deviation of the marker's position
  double ik_error_mm;                    // how far the stage's nearest reachable pose is
  std::vector<std::string> at_limit;     // joints the inverse kinematics left at a limit
  // The pose rests on the photometric step's hundreds of marker pixels: then a few feature
  // inliers (only seeding it) are no doubt; its position sigma says how well it is held.
  bool photometric = false;
};

// The doubts, in words ("12 inliers", "stage.x at its limit"); empty: the frame is trusted.
std::vector<std::string> confidence_doubts(const FrameFigures& figures, const ConfidenceLimits& limits);

}  // namespace semtwin::mapping
