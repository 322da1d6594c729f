// The camera's tone response (photometric calibration) from frames of a still scene at known
// relative exposures: value / 255 = (exposure * radiance + black)^gamma, the model the set-up's
// {"gamma": g} response and the IR camera model share, with its 1-sigma and residual.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace semtwin::calibration {

struct ResponseOptions {
  double dark_below = 10, saturated_above = 245;  // 8-bit values left out (noise floor, clipping)
  int max_pixels = 40000;                          // a regular sample of the frame (the fit's speed)
};

struct ResponseFit {
  double gamma = 1;
  double sigma_gamma = 0;
  double black_level = 0;   // linear, 0..1 scale (the radiance of a black scene)
  double rms_255 = 0;       // residual in 8-bit code values
  int pixels_used = 0;      // pixels with at least two usable exposures
  int samples_used = 0;     // (pixel, frame) pairs in the fit
};

// `frames` are 8-bit grey frames of one still scene; `exposures` their relative exposure (time or
// gain), one each. Throws InvalidInput for fewer than 3 frames, exposures not positive or spanning
// less than a factor of 2, frames of different sizes or depths, and too few usable pixels.
ResponseFit fit_response(const std::vector<cv::Mat>& frames, const std::vector<double>& exposures,
                         const std::vector<std::string>& sources, const ResponseOptions& options = {});

}  // namespace semtwin::calibration
