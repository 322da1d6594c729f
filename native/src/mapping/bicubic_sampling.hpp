// Bicubic sampling of a float image (Keys' cubic convolution, a = -1/2), with the interpolated
// surface's gradient: the photometric step's read of the frame at a projected pixel.
//
// Promises: at integer positions the sample is the pixel; a linear or quadratic ramp is
// reproduced exactly (to float rounding) at any offset, and so is the gradient of a linear one;
// the gradient is the derivative of the interpolated surface itself (not a finite difference), so
// it agrees with that surface's finite differences. False, and nothing written, where the 4x4
// support leaves the image.
//
// Why bicubic: bilinear interpolation would blur the frame by f(1 - f) px^2 along each axis,
// differently with each sub-pixel offset: an anisotropic blur that the alignment reads as a change
// of scale (40 um of depth for half a pixel of shift); the smoothed images are band-limited enough
// for cubic convolution to be near-exact. Inline: it runs for every pixel of every iteration.
#pragma once

#include <opencv2/core.hpp>

namespace semtwin::mapping::photometric {

// The weights of the four neighbours x0 - 1 .. x0 + 2 for a fractional offset f in [0, 1).
inline void cubic_weights(float f, float w[4]) {
  const float f2 = f * f, f3 = f2 * f;
  w[0] = -0.5f * f3 + f2 - 0.5f * f;
  w[1] = 1.5f * f3 - 2.5f * f2 + 1.0f;
  w[2] = -1.5f * f3 + 2.0f * f2 + 0.5f * f;
  w[3] = 0.5f * f3 - 0.5f * f2;
}

// The derivatives of those weights in f.
inline void cubic_slopes(float f, float w[4]) {
  const float f2 = f * f;
  w[0] = -1.5f * f2 + 2.0f * f - 0.5f;
  w[1] = 4.5f * f2 - 5.0f * f;
  w[2] = -4.5f * f2 + 4.0f * f + 0.5f;
  w[3] = 1.5f * f2 - f;
}

// Whether the 4x4 support around (x, y) is inside the image (CV_32F).
inline bool in_support(const cv::Mat& image, double x, double y) {
  return x >= 1 && y >= 1 && x < image.cols - 2 && y < image.rows - 2;
}

inline bool sample(const cv::Mat& image, double x, double y, float& out) {
  if (!in_support(image, x, y)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  float wx[4], wy[4];
  cubic_weights(static_cast<float>(x - x0), wx);
  cubic_weights(static_cast<float>(y - y0), wy);
  float sum = 0;
  for (int j = 0; j < 4; ++j) {
    const float* r = image.ptr<float>(y0 - 1 + j) + x0 - 1;
    sum += wy[j] * (wx[0] * r[0] + wx[1] * r[1] + wx[2] * r[2] + wx[3] * r[3]);
  }
  out = sum;
  return true;
}

// The same, with the surface's gradient (per pixel of x and y), in one pass over the support.
inline bool sample_with_gradient(const cv::Mat& image, double x, double y, float& value, float& gx, float& gy) {
  if (!in_support(image, x, y)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  float wx[4], wy[4], sx[4], sy[4];
  cubic_weights(fx, wx);
  cubic_weights(fy, wy);
  cubic_slopes(fx, sx);
  cubic_slopes(fy, sy);
  value = gx = gy = 0;
  for (int j = 0; j < 4; ++j) {
    const float* r = image.ptr<float>(y0 - 1 + j) + x0 - 1;
    const float along = wx[0] * r[0] + wx[1] * r[1] + wx[2] * r[2] + wx[3] * r[3];
    const float slope = sx[0] * r[0] + sx[1] * r[1] + sx[2] * r[2] + sx[3] * r[3];
    value += wy[j] * along;
    gx += wy[j] * slope;
    gy += sy[j] * along;
  }
  return true;
}

}  // namespace semtwin::mapping::photometric
