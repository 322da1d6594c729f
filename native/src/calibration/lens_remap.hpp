// The calibrated lens applied to whole images, for renderers that draw an ideal pinhole (Cycles):
// distort_image turns a pinhole render into the frame the real, distorting lens would give;
// undistort_image does the reverse for a captured frame. Both keep K: only the distortion moves
// pixels, so a point's ideal pixel is the same in the pinhole image and in the undistorted frame.
#pragma once

#include <opencv2/core.hpp>

#include "geometry/camera.hpp"

namespace semtwin::calibration {

enum class Resampling { linear, nearest };  // nearest for label and position images

// out(p) = pinhole(ideal pixel of p); pixels whose ideal pixel falls outside the pinhole image are 0.
cv::Mat distort_image(const cv::Mat& pinhole, const geometry::Camera& camera, Resampling resampling = Resampling::linear);
// out(q) = frame(measured pixel of q); pixels seen outside the frame are 0.
cv::Mat undistort_image(const cv::Mat& frame, const geometry::Camera& camera, Resampling resampling = Resampling::linear);

}  // namespace semtwin::calibration
