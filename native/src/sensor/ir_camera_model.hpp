// A model of an analogue IR chamber camera, to turn the twin's clean renders into frames that
// look captured: what a real camera does to light that a renderer does not. Used to make test
// and demo sequences; never applied to the twin's own reference renders.
//
// In order: lens blur (Gaussian PSF) and the video bandwidth's extra blur along the lines,
// vignetting (radial fall-off), exposure gain, fixed-pattern gain (each pixel's own, the same in
// every frame), black level, photon shot noise (variance proportional to the signal) and read
// noise, analogue line jitter (each video line shifted horizontally by a small random amount, as a
// PAL digitiser's line sync does) and the second field's offset (interlacing), a knee (highlights
// compressed), gamma encoding, quantisation with clipping to the output depth, and JPEG.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace semtwin {

struct IrCameraModel {
  double blur_sigma_px = 0.7;        // lens + sensor PSF
  double vignetting = 0.25;          // relative fall-off at the image corners
  double gain = 1.0;                 // exposure: linear radiance x gain (1 keeps the render's scale)
  double black_level = 0.02;         // added before noise, on a 0..1 scale
  double shot_noise = 0.004;         // variance per unit signal (0..1 scale)
  double read_noise = 0.008;         // standard deviation (0..1 scale)
  double line_jitter_px = 0.15;      // standard deviation of each line's horizontal shift
  double gamma = 1.0 / 2.2;          // output encoding, as an analogue camera's
  int bit_depth = 8;                 // 8 or 16
  std::uint64_t seed = 1;            // same seed, same frame
  double blur_along_lines_px = 0;    // extra Gaussian sigma along the lines (x): the video bandwidth
  double fixed_pattern_gain = 0;     // standard deviation of each pixel's own gain
  std::uint64_t pattern_seed = 7;    // the sensor's pattern: the same for every frame of one camera
  double interlace_offset_px = 0;    // the odd lines' (second field's) horizontal offset
  double knee = 1;                   // signal (0..1, before gamma) above which highlights compress...
  double knee_slope = 0.5;           // ...by this slope
  int jpeg_quality = 0;              // 1-100: the frame goes through JPEG (8 bits only); 0: not
};

// `linear` is a single-channel CV_32F image of linear radiance (about 0..1). Returns CV_8U or
// CV_16U. Throws InvalidInput for an empty, multi-channel or non-float image, non-finite pixels,
// or model parameters out of range.
cv::Mat simulate_ir_capture(const cv::Mat& linear, const IrCameraModel& model = {});

// The model's parameters against their ranges: InvalidInput naming the first out of range (the
// same checks simulate_ir_capture makes), for a model taken before its first frame.
void check_camera_model(const IrCameraModel& model);

}  // namespace semtwin
