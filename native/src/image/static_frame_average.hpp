// A temporal noise filter for a camera looking at a still scene: the running mean of the frames
// since the scene last changed. A static stage filmed for N frames gives N times less noise
// variance; as soon as anything moves (a pixel share beyond what the noise explains differs from
// the mean), the average restarts from the new frame, so a moving stage is never smeared.
// Given the camera's tone response, the frames are averaged in linear radiance and the mean is
// encoded again: a mean of encoded values is biased wherever the response curves (a concave gamma
// reads noise as darkening, most in the dark), and the photometric step then sees a marker whose
// edges have moved.
//
//   StaticFrameAverage average({.max_frames = 32});
//   const GrayImage& filtered = average.push(frame);  // average.count() frames in it
#pragma once

#include <vector>

#include "image/gray_image.hpp"
#include "image/tone_response.hpp"

namespace semtwin {

struct StaticFrameAverageOptions {
  int max_frames = 32;          // then a moving window: each new frame weighs 1 / max_frames
  double change_sigmas = 5.0;   // a pixel "changed" when it differs from the mean by this many noise sigmas...
  double changed_fraction = 0.002;  // ...and the scene changed when this share of pixels did
  double min_noise = 0.5;       // floor of the noise estimate (0-255 scale): quantisation alone
  ToneResponse response = ToneResponse::linear_response();  // how the frames encode radiance
};

class StaticFrameAverage {
 public:
  explicit StaticFrameAverage(const StaticFrameAverageOptions& options = {});
  // Adds a frame and returns the current average. A frame of another size restarts the average.
  // Throws InvalidInput for an empty frame.
  const GrayImage& push(const GrayImage& frame);
  void reset() { count_ = 0; }
  int count() const { return count_; }         // frames in the average
  double noise() const { return noise_; }      // per-frame noise sigma, estimated (0-255)
  bool restarted() const { return restarted_; }  // the last push found the scene changed

 private:
  StaticFrameAverageOptions options_;
  GrayImage mean_;              // encoded, as the frames are
  std::vector<float> linear_;   // the mean in linear radiance (0..1), unless the response is linear
  int count_ = 0;
  double noise_ = 0;
  bool restarted_ = false;
};

}  // namespace semtwin
