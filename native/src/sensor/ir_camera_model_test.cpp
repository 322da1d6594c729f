#include "sensor/ir_camera_model.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/error.hpp"

namespace semtwin {
namespace {

cv::Mat flat(float v, int w = 64, int h = 48) { return cv::Mat(h, w, CV_32F, cv::Scalar(v)); }

TEST(IrCameraModel, SameSeedSameFrameOtherSeedOtherNoise) {
  IrCameraModel m;
  const cv::Mat a = simulate_ir_capture(flat(0.3f), m), b = simulate_ir_capture(flat(0.3f), m);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  m.seed = 2;
  EXPECT_GT(cv::norm(a, simulate_ir_capture(flat(0.3f), m), cv::NORM_L1), 0.0);
}

TEST(IrCameraModel, NoiseGrowsWithSignalAsShotNoiseDoes) {
  IrCameraModel m;
  m.vignetting = 0;
  m.blur_sigma_px = 0;
  m.line_jitter_px = 0;
  m.gamma = 1.0;
  m.bit_depth = 16;
  m.read_noise = 0.0;
  m.black_level = 0.0;
  cv::Scalar mean_dark, sd_dark, mean_bright, sd_bright;
  cv::meanStdDev(simulate_ir_capture(flat(0.05f, 256, 256), m), mean_dark, sd_dark);
  cv::meanStdDev(simulate_ir_capture(flat(0.45f, 256, 256), m), mean_bright, sd_bright);
  // Shot noise: variance proportional to the signal, so sd ratio = sqrt(9) = 3.
  EXPECT_NEAR(sd_bright[0] / sd_dark[0], 3.0, 0.15);
  EXPECT_NEAR(mean_bright[0] / 65535.0, 0.45, 0.002);
  EXPECT_NEAR(sd_bright[0] / 65535.0, std::sqrt(m.shot_noise * 0.45), 0.002);
}

TEST(IrCameraModel, VignettingDarkensTheCorners) {
  IrCameraModel m;
  m.shot_noise = m.read_noise = 0;
  m.line_jitter_px = 0;
  m.gamma = 1;
  m.black_level = 0;
  m.vignetting = 0.3;
  const cv::Mat out = simulate_ir_capture(flat(0.5f, 101, 81), m);
  EXPECT_NEAR(out.at<std::uint8_t>(40, 50), 128, 1);
  EXPECT_NEAR(out.at<std::uint8_t>(0, 0), std::round(0.5 * 0.7 * 255), 1);
}

TEST(IrCameraModel, BlurSpreadsAnEdgeAndKeepsItsPlace) {
  IrCameraModel m;
  m.shot_noise = m.read_noise = m.vignetting = m.black_level = 0;
  m.line_jitter_px = 0;
  m.gamma = 1;
  m.blur_sigma_px = 1.5;
  m.bit_depth = 16;
  cv::Mat edge = flat(0.0f, 64, 8);
  edge.colRange(32, 64).setTo(0.8);
  const cv::Mat out = simulate_ir_capture(edge, m);
  const double left = out.at<std::uint16_t>(4, 31) / 65535.0, right = out.at<std::uint16_t>(4, 32) / 65535.0;
  EXPECT_GT(left, 0.05);  // blurred
  EXPECT_NEAR(left + right, 0.8, 0.01);  // symmetric about the edge between columns 31 and 32
}

// A camera with nothing but the effect under test (16 bits, linear, noiseless).
IrCameraModel bare() {
  IrCameraModel m;
  m.blur_sigma_px = m.vignetting = m.black_level = m.shot_noise = m.read_noise = m.line_jitter_px = 0;
  m.gamma = 1.0;
  m.bit_depth = 16;
  return m;
}

cv::Mat as_float(const cv::Mat& out) {
  cv::Mat f;
  out.convertTo(f, CV_32F, out.depth() == CV_16U ? 1.0 / 65535 : 1.0 / 255);
  return f;
}

TEST(IrCameraModel, TheFixedPatternIsTheSensorsOwnInEveryFrame) {
  IrCameraModel m = bare();
  m.fixed_pattern_gain = 0.02;
  const cv::Mat a = as_float(simulate_ir_capture(flat(0.5f), m));
  m.seed = 99;  // another frame of the same camera
  EXPECT_EQ(cv::norm(a, as_float(simulate_ir_capture(flat(0.5f), m)), cv::NORM_INF), 0.0);
  cv::Scalar mean, sd;
  cv::meanStdDev(a, mean, sd);
  EXPECT_NEAR(sd[0], 0.5 * 0.02, 0.002);
  m.pattern_seed = 8;  // another camera
  EXPECT_GT(cv::norm(a, as_float(simulate_ir_capture(flat(0.5f), m)), cv::NORM_L1), 1.0);
}

TEST(IrCameraModel, BlurAlongTheLinesSpreadsVerticalEdgesOnly) {
  cv::Mat square = flat(0.1f);
  square(cv::Rect(16, 12, 32, 24)).setTo(0.9f);
  IrCameraModel m = bare();
  m.blur_along_lines_px = 1.5;
  const cv::Mat f = as_float(simulate_ir_capture(square, m));
  EXPECT_GT(std::abs(f.at<float>(24, 15) - 0.1f), 0.1);   // across a vertical edge: spread
  EXPECT_LT(std::abs(f.at<float>(11, 32) - 0.1f), 1e-3);  // across a horizontal one: sharp
}

TEST(IrCameraModel, TheKneeCompressesHighlightsOnly) {
  IrCameraModel m = bare();
  m.knee = 0.6;
  m.knee_slope = 0.5;
  EXPECT_NEAR(as_float(simulate_ir_capture(flat(0.4f), m)).at<float>(5, 5), 0.4, 1e-4);
  EXPECT_NEAR(as_float(simulate_ir_capture(flat(0.9f), m)).at<float>(5, 5), 0.75, 1e-4);
}

TEST(IrCameraModel, InterlacingShiftsTheSecondFieldAndJpegKeepsThePicture) {
  cv::Mat ramp(48, 64, CV_32F);
  for (int y = 0; y < ramp.rows; ++y)
    for (int x = 0; x < ramp.cols; ++x) ramp.at<float>(y, x) = 0.1f + 0.01f * x;
  IrCameraModel m = bare();
  m.interlace_offset_px = 0.5;
  const cv::Mat f = as_float(simulate_ir_capture(ramp, m));
  EXPECT_NEAR(f.at<float>(10, 20), 0.30, 1e-4);   // first field: as it was
  EXPECT_NEAR(f.at<float>(11, 20), 0.305, 1e-4);  // second: half a pixel along
  m.interlace_offset_px = 0;
  m.bit_depth = 8;
  m.jpeg_quality = 80;
  const cv::Mat j = simulate_ir_capture(ramp, m);
  m.jpeg_quality = 0;
  const cv::Mat raw = simulate_ir_capture(ramp, m);
  EXPECT_GT(cv::norm(j, raw, cv::NORM_L1), 0.0);
  EXPECT_LT(cv::norm(j, raw, cv::NORM_INF), 12.0);
}

TEST(IrCameraModel, RefusesBadInput) {
  EXPECT_THROW(simulate_ir_capture(cv::Mat()), InvalidInput);
  EXPECT_THROW(simulate_ir_capture(cv::Mat(4, 4, CV_8U, cv::Scalar(1))), InvalidInput);
  cv::Mat nan = flat(0.2f);
  nan.at<float>(3, 3) = std::nanf("");
  EXPECT_THROW(simulate_ir_capture(nan), InvalidInput);
  IrCameraModel m;
  m.bit_depth = 12;
  EXPECT_THROW(simulate_ir_capture(flat(0.2f), m), InvalidInput);
  m = {};
  m.vignetting = 2;
  EXPECT_THROW(simulate_ir_capture(flat(0.2f), m), InvalidInput);
}

TEST(IrCameraModel, RefusesBadNewParameters) {
  IrCameraModel m;
  m.jpeg_quality = 80;
  m.bit_depth = 16;
  EXPECT_THROW(simulate_ir_capture(flat(0.3f), m), InvalidInput);
  m = IrCameraModel();
  m.knee = 0;
  EXPECT_THROW(simulate_ir_capture(flat(0.3f), m), InvalidInput);
  m = IrCameraModel();
  m.fixed_pattern_gain = -0.1;
  EXPECT_THROW(simulate_ir_capture(flat(0.3f), m), InvalidInput);
}

}  // namespace
}  // namespace semtwin
