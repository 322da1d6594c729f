#include "calibration/response_fit.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace semtwin::calibration {
namespace {

struct Samples {
  std::vector<double> value;     // 0..1
  std::vector<double> exposure;  // of its frame
  std::vector<int> pixel;        // index into the pixel list
  int pixels = 0;
};

struct Fit {
  double cost = 0, black = 0;
  std::vector<double> radiance;
};

// For one gamma: linearised values u = value^(1/gamma) = exposure * E_pixel + black, a linear
// least squares in (E per pixel, black), solved exactly (E eliminated, a quadratic in black);
// the cost is then measured on the encoded values, the camera's own noise.
Fit fit_at(const Samples& s, double gamma) {
  const std::size_t n = s.value.size();
  std::vector<double> u(n), stt(static_cast<std::size_t>(s.pixels), 0), stu(static_cast<std::size_t>(s.pixels), 0),
      st(static_cast<std::size_t>(s.pixels), 0);
  for (std::size_t k = 0; k < n; ++k) {
    u[k] = std::pow(s.value[k], 1.0 / gamma);
    const auto p = static_cast<std::size_t>(s.pixel[k]);
    stt[p] += s.exposure[k] * s.exposure[k], stu[p] += s.exposure[k] * u[k], st[p] += s.exposure[k];
  }
  // E_p(b) = (stu_p - b st_p) / stt_p; the residual u - b - t E_p(b) = (u - t stu/stt) - b (1 - t st/stt).
  double aa = 0, ab = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const auto p = static_cast<std::size_t>(s.pixel[k]);
    const double a = u[k] - s.exposure[k] * stu[p] / stt[p], b = 1 - s.exposure[k] * st[p] / stt[p];
    aa += b * b, ab += a * b;
  }
  Fit f;
  f.black = aa > 0 ? std::max(0.0, ab / aa) : 0.0;
  f.radiance.resize(static_cast<std::size_t>(s.pixels));
  for (std::size_t p = 0; p < f.radiance.size(); ++p) f.radiance[p] = (stu[p] - f.black * st[p]) / stt[p];
  for (std::size_t k = 0; k < n; ++k) {
    const double lin = std::max(0.0, s.exposure[k] * f.radiance[static_cast<std::size_t>(s.pixel[k])] + f.black);
    const double r = 255.0 * (std::pow(lin, gamma) - s.value[k]);
    f.cost += r * r;
  }
  return f;
}

}  // namespace

ResponseFit fit_response(const std::vector<cv::Mat>& frames, const std::vector<double>& exposures,
                         const std::vector<std::string>& sources, const ResponseOptions& options) {
  if (frames.size() < 3)
    throw InvalidInput("too few frames: " + std::to_string(frames.size()) +
                       " given, the response needs at least 3 of one still scene at different exposures");
  if (exposures.size() != frames.size() || sources.size() != frames.size())
    throw InvalidInput("fit_response: " + std::to_string(frames.size()) + " frames but " +
                       std::to_string(exposures.size()) + " exposures: give one exposure per frame");
  double lo = 1e300, hi = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!(exposures[i] > 0) || !std::isfinite(exposures[i]))
      throw InvalidInput(sources[i] + ": its exposure must be a positive number, got " + std::to_string(exposures[i]));
    lo = std::min(lo, exposures[i]), hi = std::max(hi, exposures[i]);
    if (frames[i].empty() || frames[i].type() != CV_8UC1)
      throw InvalidInput(sources[i] + ": expected an 8-bit grey frame");
    if (frames[i].size() != frames[0].size())
      throw InvalidInput(sources[i] + ": its size differs from " + sources[0] + "'s: one camera, one scene");
  }
  if (hi < 2 * lo)
    throw InvalidInput("exposures all alike (degenerate): they span a factor of " + std::to_string(hi / lo).substr(0, 4) +
                       ", at least 2 is needed (better 8 or more): vary the exposure time or gain between frames");

  // A regular sample of pixels; of each, the frames where it is neither dark nor clipped.
  const int w = frames[0].cols, h = frames[0].rows;
  const int stride = std::max(1, static_cast<int>(std::ceil(std::sqrt(double(w) * h / options.max_pixels))));
  Samples s;
  for (int y = 0; y < h; y += stride)
    for (int x = 0; x < w; x += stride) {
      int usable = 0;
      for (const cv::Mat& f : frames) {
        const double v = f.at<std::uint8_t>(y, x);
        usable += v > options.dark_below && v < options.saturated_above;
      }
      if (usable < 2) continue;
      for (std::size_t i = 0; i < frames.size(); ++i) {
        const double v = frames[i].at<std::uint8_t>(y, x);
        if (v <= options.dark_below || v >= options.saturated_above) continue;
        s.value.push_back(v / 255.0), s.exposure.push_back(exposures[i] / hi), s.pixel.push_back(s.pixels);
      }
      ++s.pixels;
    }
  if (s.pixels < 50)
    throw InvalidInput("too few usable pixels (" + std::to_string(s.pixels) +
                       "): nearly every pixel is dark or clipped in all but one frame; choose exposures that leave "
                       "the scene's mid-tones unclipped in at least two frames");

  // Golden-section search of gamma on the encoded residual, then its curvature for the sigma.
  double a = 0.1, b = 3.0;
  const double phi = (std::sqrt(5.0) - 1) / 2;
  double c = b - phi * (b - a), d = a + phi * (b - a);
  double fc = fit_at(s, c).cost, fd = fit_at(s, d).cost;
  while (b - a > 1e-6) {
    if (fc < fd) b = d, d = c, fd = fc, c = b - phi * (b - a), fc = fit_at(s, c).cost;
    else a = c, c = d, fc = fd, d = a + phi * (b - a), fd = fit_at(s, d).cost;
  }
  ResponseFit out;
  out.gamma = (a + b) / 2;
  const Fit best = fit_at(s, out.gamma);
  const auto n = static_cast<double>(s.value.size());
  const double dof = n - s.pixels - 2;
  out.rms_255 = std::sqrt(best.cost / n);
  out.black_level = best.black;
  const double step = 1e-3;
  const double curvature = (fit_at(s, out.gamma + step).cost - 2 * best.cost + fit_at(s, out.gamma - step).cost) / (step * step);
  // The cost is a sum of squares of residuals with variance cost/dof: var(gamma) = 2 sigma^2 / C''.
  out.sigma_gamma = curvature > 0 && dof > 0 ? std::sqrt(2 * best.cost / dof / curvature) : INFINITY;
  out.pixels_used = s.pixels;
  out.samples_used = static_cast<int>(s.value.size());
  return out;
}

}  // namespace semtwin::calibration
