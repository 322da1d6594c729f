// How a camera (or a renderer's file output) encodes linear radiance into its pixel values, and
// its inverse: photometric comparisons between a render and a frame are only unbiased on linear
// radiance, where blur is symmetric and gain and black level are affine. No OpenCV here: the set-up
// holds a response; the images it applies to are image/linear_radiance.hpp's.
#pragma once

#include <string>

namespace semtwin {

struct ToneResponse {
  enum class Kind { linear, srgb, gamma };
  Kind kind = Kind::linear;
  double gamma = 1.0;  // Kind::gamma: encoded = linear^gamma (an analogue camera: about 0.45)

  static ToneResponse linear_response() { return {}; }
  static ToneResponse srgb() { return {Kind::srgb, 1.0}; }
  // Throws InvalidInput unless 0 < gamma <= 4.
  static ToneResponse power(double gamma);

  // An encoded value on the 0-255 scale to linear radiance on 0..1.
  double to_linear(double encoded_255) const;
  // Its inverse: linear radiance (clamped to 0..1) to an encoded value on the 0-255 scale.
  double to_encoded(double linear) const;
  std::string describe() const;
};

}  // namespace semtwin
