#include "sensor/ir_camera_model.hpp"

#include <cmath>
#include <random>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.hpp"

namespace semtwin {

namespace {

void check(const cv::Mat& linear, const IrCameraModel& m) {
  if (linear.empty()) throw InvalidInput("simulate_ir_capture: the image is empty");
  if (linear.type() != CV_32FC1)
    throw InvalidInput("simulate_ir_capture: expected a single-channel float32 image of linear radiance");
  if (!cv::checkRange(linear)) throw InvalidInput("simulate_ir_capture: the image holds NaN or infinite pixels");
  check_camera_model(m);
}

}  // namespace

void check_camera_model(const IrCameraModel& m) {
  auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!in(m.blur_sigma_px, 0, 20)) throw InvalidInput("simulate_ir_capture: blur_sigma_px must lie in [0, 20]");
  if (!in(m.vignetting, 0, 1)) throw InvalidInput("simulate_ir_capture: vignetting must lie in [0, 1]");
  if (!in(m.gain, 1e-6, 1e6)) throw InvalidInput("simulate_ir_capture: gain must be positive");
  if (!in(m.black_level, 0, 1)) throw InvalidInput("simulate_ir_capture: black_level must lie in [0, 1]");
  if (!in(m.shot_noise, 0, 1) || !in(m.read_noise, 0, 1))
    throw InvalidInput("simulate_ir_capture: noise levels must lie in [0, 1]");
  if (!in(m.line_jitter_px, 0, 10)) throw InvalidInput("simulate_ir_capture: line_jitter_px must lie in [0, 10]");
  if (!in(m.gamma, 0.1, 10)) throw InvalidInput("simulate_ir_capture: gamma must lie in [0.1, 10]");
  if (m.bit_depth != 8 && m.bit_depth != 16) throw InvalidInput("simulate_ir_capture: bit_depth must be 8 or 16");
  if (!in(m.blur_along_lines_px, 0, 20)) throw InvalidInput("simulate_ir_capture: blur_along_lines_px must lie in [0, 20]");
  if (!in(m.fixed_pattern_gain, 0, 0.5)) throw InvalidInput("simulate_ir_capture: fixed_pattern_gain must lie in [0, 0.5]");
  if (!in(m.interlace_offset_px, -10, 10)) throw InvalidInput("simulate_ir_capture: interlace_offset_px must lie in [-10, 10]");
  if (!in(m.knee, 0.05, 1) || !in(m.knee_slope, 0, 1))
    throw InvalidInput("simulate_ir_capture: knee must lie in [0.05, 1] and knee_slope in [0, 1]");
  if (m.jpeg_quality < 0 || m.jpeg_quality > 100 || (m.jpeg_quality > 0 && m.bit_depth != 8))
    throw InvalidInput("simulate_ir_capture: jpeg_quality must lie in 0-100, and JPEG needs bit_depth 8");
}

cv::Mat simulate_ir_capture(const cv::Mat& linear, const IrCameraModel& m) {
  check(linear, m);
  const int w = linear.cols, h = linear.rows;
  cv::Mat signal;
  const double blur_x = std::sqrt(m.blur_sigma_px * m.blur_sigma_px + m.blur_along_lines_px * m.blur_along_lines_px);
  if (blur_x > 0) {
    cv::GaussianBlur(linear, signal, cv::Size(0, 0), blur_x, m.blur_sigma_px > 0 ? m.blur_sigma_px : 1e-6,
                     cv::BORDER_REFLECT);
  } else {
    signal = linear.clone();
  }
  std::mt19937_64 pattern_rng(m.pattern_seed);
  std::normal_distribution<double> pattern(0.0, 1.0);

  std::mt19937_64 rng(m.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  const double cx = (w - 1) / 2.0, cy = (h - 1) / 2.0;
  const double corner2 = cx * cx + cy * cy;
  cv::Mat noisy(h, w, CV_32F);
  for (int y = 0; y < h; ++y) {
    const float* src = signal.ptr<float>(y);
    float* dst = noisy.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const double r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / std::max(corner2, 1.0);
      const double own_gain = m.fixed_pattern_gain > 0 ? 1.0 + m.fixed_pattern_gain * pattern(pattern_rng) : 1.0;
      double v = std::max(0.0, double(src[x])) * m.gain * own_gain * (1.0 - m.vignetting * r2) + m.black_level;
      const double sigma = std::sqrt(m.shot_noise * v + m.read_noise * m.read_noise);
      dst[x] = float(v + sigma * unit(rng));
    }
  }

  // Line jitter: each line resampled at a shifted position (linear interpolation, edges clamped).
  cv::Mat jittered(h, w, CV_32F);
  for (int y = 0; y < h; ++y) {
    const double shift = (m.line_jitter_px > 0 ? m.line_jitter_px * unit(rng) : 0.0) + (y % 2 ? m.interlace_offset_px : 0.0);
    const float* src = noisy.ptr<float>(y);
    float* dst = jittered.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const double sx = std::clamp(x + shift, 0.0, double(w - 1));
      const int x0 = std::min(int(sx), w - 2 < 0 ? 0 : w - 2);
      const double f = w > 1 ? sx - x0 : 0.0;
      dst[x] = w > 1 ? float((1 - f) * src[x0] + f * src[x0 + 1]) : src[0];
    }
  }

  const double full = m.bit_depth == 8 ? 255.0 : 65535.0;
  cv::Mat out(h, w, m.bit_depth == 8 ? CV_8U : CV_16U);
  for (int y = 0; y < h; ++y) {
    const float* src = jittered.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      double v = std::clamp(double(src[x]), 0.0, 1.0);
      if (v > m.knee) v = m.knee + (v - m.knee) * m.knee_slope;
      const double encoded = std::pow(v, m.gamma);
      const double q = std::round(encoded * full);
      if (m.bit_depth == 8) out.at<std::uint8_t>(y, x) = std::uint8_t(q);
      else out.at<std::uint16_t>(y, x) = std::uint16_t(q);
    }
  }
  if (m.jpeg_quality > 0) {
    std::vector<std::uint8_t> bytes;
    cv::imencode(".jpg", out, bytes, {cv::IMWRITE_JPEG_QUALITY, m.jpeg_quality});
    out = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  }
  return out;
}

}  // namespace semtwin
