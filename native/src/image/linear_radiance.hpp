// An encoded image's linear radiance through its tone response (image/tone_response.hpp), as an
// OpenCV float image for the photometric comparisons and the frame average.
#pragma once

#include <opencv2/core.hpp>

#include "image/gray_image.hpp"
#include "image/tone_response.hpp"

namespace semtwin {

// The linear image (CV_32F, 0..1) of the part x0 <= x < x1, y0 <= y < y1 of an encoded one (the whole
// image by default), through a table: fast enough to run on every frame.
cv::Mat linearised(const GrayImage& encoded, const ToneResponse& response, int x0 = 0, int y0 = 0, int x1 = -1,
                     int y1 = -1);

}  // namespace semtwin
