// The smoothing both sides of the photometric comparison get, and the frame's response correction
// ahead of it.
//
// Promises: `smoothed` is one Gaussian of the given sigma with replicated borders, the same for
// the template's components and the frame (so that their noise and edges are filtered alike).
// `corrected_frame` raises each pixel (floored at kDarkest) to the power 1 + e and then smooths it,
// and gives the smoothed derivative of that in e; at e = 0 it is the floored frame smoothed.
#pragma once

#include <opencv2/core.hpp>

namespace semtwin::mapping::photometric {

// The logarithm's floor: darker values are taken as this.
constexpr float kDarkest = 1e-6f;

// `linear` (CV_32F) smoothed by a Gaussian of `sigma` px.
cv::Mat smoothed(const cv::Mat& linear, double sigma);

// The response is corrected pixel by pixel before any smoothing, as the camera bent each pixel's
// radiance after its optics blurred it (bending the smoothed picture instead would bend the edges'
// profiles the wrong way round, and read that as depth). Not rescaled (Box and Cox's geometric
// mean): that seeks the power that makes the noise even, which for shot noise is not the
// camera's curve.
void corrected_frame(const cv::Mat& linear, double e, double sigma, cv::Mat& image, cv::Mat& slope);

}  // namespace semtwin::mapping::photometric
