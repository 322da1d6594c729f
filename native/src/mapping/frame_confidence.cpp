#include "mapping/frame_confidence.hpp"

#include <sstream>

namespace semtwin::mapping {

namespace {

std::string fixed(double v, int precision) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(precision);
  s << v;
  return s.str();
}

}  // namespace

std::vector<std::string> confidence_doubts(const FrameFigures& f, const ConfidenceLimits& limits) {
  std::vector<std::string> doubts;
  if (f.inliers < limits.inliers && !f.photometric) doubts.push_back(std::to_string(f.inliers) + " inliers");
  if (f.rms_px > limits.rms_px) doubts.push_back("RMS " + fixed(f.rms_px, 2) + " px");
  if (f.sigma_mm > limits.sigma_mm) doubts.push_back("position sigma " + fixed(f.sigma_mm, 3) + " mm");
  if (f.ik_error_mm > limits.ik_error_mm)
    doubts.push_back("the stage reaches the pose only within " + fixed(f.ik_error_mm, 3) + " mm");
  for (const std::string& j : f.at_limit) doubts.push_back(j + " at its limit");
  return doubts;
}

}  // namespace semtwin::mapping
