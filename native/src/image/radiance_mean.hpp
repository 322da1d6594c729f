// The mean of several pictures of one scene, taken in linear radiance and encoded again: Monte
// Carlo renders of the same view with independent seeds, say. Their noise falls by sqrt(count);
// a mean of the encoded values would be biased where the response curves (sRGB, gamma).
//
//   RadianceMean mean(ToneResponse::srgb());
//   mean.add(render_seed_0);
//   mean.add(render_seed_1);
//   const GrayImage view = mean.encoded();  // as the renders encode, 0-255
#pragma once

#include <vector>

#include "image/gray_image.hpp"
#include "image/tone_response.hpp"

namespace semtwin {

class RadianceMean {
 public:
  explicit RadianceMean(const ToneResponse& response);
  // Throws InvalidInput for an empty picture or one whose size differs from the first's.
  void add(const GrayImage& picture);
  int count() const { return count_; }
  // The mean, encoded as the pictures are (0-255). Throws InvalidInput before the first add.
  GrayImage encoded() const;

 private:
  ToneResponse response_;
  int width_ = 0, height_ = 0, count_ = 0;
  std::vector<double> sum_;  // linear radiance, 0..1 per picture
};

}  // namespace semtwin
