#include "mapping/photometric_alignment.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "image/linear_radiance.hpp"
#include "mapping/bicubic_sampling.hpp"
#include "mapping/marker_surface_sampling.hpp"
#include "mapping/median_finder.hpp"
#include "mapping/photometric_normal_equations.hpp"
#include "mapping/photometric_projection.hpp"
#include "mapping/photometric_smoothing.hpp"
#include "mapping/surface_components.hpp"

namespace semtwin::mapping {

namespace {

constexpr double kPi = 3.14159265358979323846;
// The frame's response correction is fitted as an exponent within 1 -+ this (down to a linear
// camera read through the set-up's gamma 0.45).
constexpr double kMaxResponse = 0.6;
constexpr double kMaxResponseStep = 0.05;
constexpr double kResponseTolerance = 3e-3;  // a fifth of one frame's scatter in the exponent

}  // namespace

// The step's units (marker_surface_sampling.hpp, bicubic_sampling.hpp, photometric_smoothing.hpp, ...).
using namespace photometric;

MarkerSurface sample_marker_surface(const GrayImage& render, const std::vector<std::uint8_t>& marker_mask,
                                    const MarkerModel& marker, const geometry::Camera& camera,
                                    const geometry::Pose& camera_from_marker, const MarkerSurfaceOptions& options) {
  const int w = render.width(), h = render.height();
  if (!marker_mask.empty() && marker_mask.size() != static_cast<std::size_t>(w) * h)
    throw InvalidInput("marker surface: the mask is " + std::to_string(marker_mask.size()) + " pixels, the render " +
                       std::to_string(w) + "x" + std::to_string(h));
  if (!(options.smoothing_sigma_px > 0)) throw InvalidInput("marker surface: the smoothing must be positive");
  MarkerSurface surface;
  surface.smoothing_sigma_px = options.smoothing_sigma_px;
  if (render.empty()) return surface;
  MarkerPixels pixels;
  if (!marker_pixels(w, h, marker_mask, marker, camera, camera_from_marker, pixels)) return surface;
  // Two of the widest template blur's sigmas inside, so that nothing behind the marker leaks in.
  if (options.blur_levels < 2 || !(options.blur_step_px2 > 0))
    throw InvalidInput("marker surface: at least 2 blur levels of a positive step are needed");
  const double widest = std::sqrt(options.smoothing_sigma_px * options.smoothing_sigma_px +
                                  (options.blur_levels - 1) * options.blur_step_px2);
  const int inset = static_cast<int>(std::ceil(2 * widest));
  cv::Mat inner;
  cv::erode(pixels.support, inner, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * inset + 1, 2 * inset + 1)));
  std::array<int, 12> id{};
  const int groups = brightness_groups(pixels, inner, id);
  const std::vector<std::vector<cv::Mat>> level =
      blurred_components(linearised(render, options.render_response), pixels.face, id, groups, options);
  surface.levels = options.blur_levels;
  surface.blur_step_px2 = options.blur_step_px2;
  surface.groups = groups;
  add_textured_pixels(level, pixels, inner, options, surface);
  return surface;
}

namespace {

// The parameters' places in the step (after rotation 3 and translation 3), then one gain per
// brightness group from kPhotometricDense on.
constexpr int kBlur = 6, kAnisotropy = 7, kOffset = 8, kSlopeX = 9, kSlopeY = 10, kFalloff = 11, kResponse = 12;
constexpr int kDense = kPhotometricDense;
constexpr double kSlopeScalePx = 100;

// What the alignment fits. The model of a pixel at frame offset (xi, eta) from the marker's centre
// and rho from the principal point (in units of kSlopeScalePx):
//   offset + (1 + slope_x xi + slope_y eta + falloff rho^2) S,  S = sum_g gain_g C_g,
// C_g the group's component at the blur (variance, anisotropy). The fall-off is vignetting's
// leading term: about the image's centre, a marker there sees no slope, only a curvature, which
// reads as a change of scale just the same. `response` is the exponent beyond the set-up's (the
// frame's values to the power 1 + response).
struct SurfaceModel {
  geometry::Pose pose;
  double variance = 0, anisotropy = 0;
  Eigen::VectorXd gain;
  double offset = 0, slope_x = 0, slope_y = 0, falloff = 0;
  double response = 0;

  // The gain's factor at a pixel `across` the frame from the marker's centre, `radial` from the
  // principal point.
  double spread(const Eigen::Vector2d& across, double radial) const {
    return 1 + slope_x * across.x() + slope_y * across.y() + falloff * radial;
  }
};

// The bounds the blur, its anisotropy and the response's exponent stay within.
struct ModelBounds {
  double max_variance = 0, max_anisotropy = 0;
};

// The part of the frame the marker can reach from the initial pose, and where each template
// pixel projects there at that pose.
struct FrameWindow {
  std::vector<Eigen::Vector2d> start;  // each pixel's projection at the initial pose
  double ux0 = 1e18, uy0 = 1e18, ux1 = -1e18, uy1 = -1e18;  // their bounding box
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // the window, clamped to the frame
};

// Empty where the window is usable, else why not.
std::string frame_window(const MarkerSurface& surface, const GrayImage& frame, const geometry::Camera& camera,
                         const geometry::Pose& initial, const PhotometricOptions& options, FrameWindow& w) {
  const std::size_t n = surface.size();
  w.start.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d c = initial * surface.marker_xyz[i];
    if (c.z() <= 0) return "the marker is behind the camera";
    w.start[i] = project(camera, c);
    w.ux0 = std::min(w.ux0, w.start[i].x()), w.uy0 = std::min(w.uy0, w.start[i].y());
    w.ux1 = std::max(w.ux1, w.start[i].x()), w.uy1 = std::max(w.uy1, w.start[i].y());
  }
  const double margin = options.max_shift_px + 3 * surface.smoothing_sigma_px + 2;
  w.x0 = std::clamp(int(std::floor(w.ux0 - margin)), 0, frame.width());
  w.y0 = std::clamp(int(std::floor(w.uy0 - margin)), 0, frame.height());
  w.x1 = std::clamp(int(std::ceil(w.ux1 + margin)), 0, frame.width());
  w.y1 = std::clamp(int(std::ceil(w.uy1 + margin)), 0, frame.height());
  if (w.x1 - w.x0 < 8 || w.y1 - w.y0 < 8) return "the marker is out of the frame";
  return {};
}

// The frame as the model sees it: the window linearised, then (with the response's exponent in
// play) raised to 1 + response and smoothed, with that image's derivative in the exponent.
//
// The response's exponent: a wrong gamma leaves the faces' levels to their gains but bends every
// edge's profile, and bent profiles move the bright cubes' edges in or out together, a change of
// scale, i.e. of depth (gamma 0.5 where the set-up says 0.45: 0.06 mm along the line of sight).
struct ResponseFrame {
  cv::Mat linear;        // the window, linearised
  cv::Mat image, slope;  // smoothed at the current exponent; its derivative (only when fitted)
  double prior = 0;      // where the exponent starts and is pulled back to
  bool fitted = false;   // whether the exponent is fitted (else held at prior)
  double sigma_px = 0;   // the smoothing

  ResponseFrame(const GrayImage& frame, const FrameWindow& w, const MarkerSurface& surface,
                const PhotometricOptions& options)
      : linear(linearised(frame, options.frame_response, w.x0, w.y0, w.x1, w.y1)),
        prior(std::clamp(options.initial_response_exponent - 1, -kMaxResponse, kMaxResponse)),
        sigma_px(surface.smoothing_sigma_px) {
    // A flat frame (black, covered) has no curve to read; it is refused later for its lack of
    // the marker.
    cv::Scalar frame_mean, frame_spread;
    cv::meanStdDev(linear, frame_mean, frame_spread);
    fitted = options.response_exponent && frame_spread[0] > 1e-4 && options.response_prior_sigma > 0;
    if (fitted || prior != 0) corrected_frame(linear, prior, sigma_px, image, slope);
    else image = smoothed(linear, sigma_px);
  }

  // The exponent after a step of it from `response`. The exponent changes the frame itself, and
  // Gauss-Newton's curvature leaves out how the frame's noise changes with it: on noisy frames
  // long steps swung between the bounds. Kept short; on far noisier frames than a camera's it may
  // still not settle, and the mapper then aligns them with the camera's exponent held.
  static double stepped(double response, double step) {
    const double response_step = std::clamp(step, -kMaxResponseStep, kMaxResponseStep);
    return std::clamp(response + response_step, -kMaxResponse, kMaxResponse);
  }

  // Moves the frame to the exponent `next` from `current` (nothing when not fitted or unchanged).
  void update(double current, double next) {
    if (fitted && next != current) corrected_frame(linear, next, sigma_px, image, slope);
  }
};

// Brightness: one least-squares gain and offset from render to frame at the initial pose, for
// every group to start from. Empty where it could be fitted, else why not.
std::string initial_brightness(SurfaceComponents& components, const cv::Mat& image, const FrameWindow& w,
                               std::size_t n, const PhotometricOptions& options, SurfaceModel& model) {
  components.set_variance(model.variance);
  double st = 0, sf = 0, stt = 0, stf = 0;
  int m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    float f;
    if (!sample(image, w.start[i].x() - w.x0, w.start[i].y() - w.y0, f)) continue;
    double t = 0;
    for (int e = components.first(i); e < components.first(i + 1); ++e) t += components.at(e).value;
    st += t, sf += f, stt += t * t, stf += t * f, ++m;
  }
  if (m < options.min_pixels) return "only " + std::to_string(m) + " textured marker pixels fall in the frame";
  const double var = stt - st * st / m;
  if (!(var > 1e-12 * m)) return "the reference's marker has no contrast";
  model.gain.setConstant((stf - st * sf / m) / var);
  model.offset = (sf - model.gain[0] * st) / m;
  return {};
}

// Per pixel, the model's residual and Jacobian at the current parameters, and what the weighted
// sums need once the robust scale is known (the gains' Jacobian is -component, per entry).
struct PixelTerms {
  std::vector<PixelLinearisation> rows;
  std::vector<double> component;  // per (pixel, active group) entry
  std::vector<char> used;         // the pixel is in view and its support in the frame
  std::vector<double> brightness, raw_residual;  // per pixel: model, frame - model (unweighted)
  std::vector<Eigen::Vector3d> points;  // in the camera, at the iteration's pose
  std::vector<Eigen::Vector2d> pixels;  // where they project, in the frame
  int count = 0;                        // pixels used

  PixelTerms(std::size_t n, std::size_t entries)
      : rows(n, PixelLinearisation{}), component(entries), used(n), brightness(n), raw_residual(n), points(n),
        pixels(n) {}
};

// The template's fixed per-pixel geometry in the frame: the offsets the gain's map is taken at,
// fixed at the initial projection (the gain's map is the frame's).
struct GainMap {
  std::vector<Eigen::Vector2d> across;  // from the marker's centre, in kSlopeScalePx
  std::vector<double> radial;           // squared distance from the principal point, likewise

  GainMap(const FrameWindow& w, const geometry::Camera& camera) : across(w.start.size()), radial(w.start.size()) {
    const Eigen::Vector2d centre(0.5 * (w.ux0 + w.ux1), 0.5 * (w.uy0 + w.uy1));
    const Eigen::Vector2d principal(camera.cx, camera.cy);
    for (std::size_t i = 0; i < w.start.size(); ++i) {
      across[i] = (w.start[i] - centre) / kSlopeScalePx;
      radial[i] = ((w.start[i] - principal) / kSlopeScalePx).squaredNorm();
    }
  }
};

// The model's residuals and their derivatives at every pixel in view (terms.count of them).
void linearise_pixels(const MarkerSurface& surface, SurfaceComponents& components, const geometry::Camera& camera,
                      const ResponseFrame& frame, const FrameWindow& w, const GainMap& map,
                      const SurfaceModel& model, PixelTerms& terms) {
  const std::size_t n = surface.size();
  const geometry::Pose& pose = model.pose;
  terms.count = 0;
  components.set_variance(model.variance);
  // Projections first, in a loop of their own: each is a chain of divisions that the sampling
  // waits on, and in one long loop body the processor could not overlap one pixel's chain with
  // the next pixel's work.
  for (std::size_t i = 0; i < n; ++i) {
    terms.points[i] = pose * surface.marker_xyz[i];
    if (terms.points[i].z() > 0) terms.pixels[i] = project(camera, terms.points[i]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    terms.used[i] = 0;
    const Eigen::Vector3d& p = terms.points[i];
    if (p.z() <= 0) continue;
    const Eigen::Vector2d& u = terms.pixels[i];
    float f, fx, fy;
    const double x = u.x() - w.x0, y = u.y() - w.y0;
    if (!sample_with_gradient(frame.image, x, y, f, fx, fy)) continue;
    double shade = 0, blur_slope = 0, anisotropy_slope = 0;
    for (int e = components.first(i); e < components.first(i + 1); ++e) {
      const int g = components.group(e);
      Component c = components.at(e);
      // The component blurred further by (anisotropy, -anisotropy) along (x, y), to first order.
      c.value += model.anisotropy * c.anisotropy;
      shade += model.gain[g] * c.value;
      blur_slope += model.gain[g] * c.slope;
      anisotropy_slope += model.gain[g] * c.anisotropy;
      terms.component[e] = c.value;
    }
    const double spread = model.spread(map.across[i], map.radial[i]);
    const double value = model.offset + spread * shade;
    for (int e = components.first(i); e < components.first(i + 1); ++e) terms.component[e] *= spread;
    blur_slope *= spread;
    anisotropy_slope *= spread;
    float response_slope = 0;
    if (frame.fitted) sample(frame.slope, x, y, response_slope);
    PixelLinearisation& row = terms.rows[i];
    row.residual = f - value;
    terms.brightness[i] = value;
    terms.raw_residual[i] = row.residual;
    // d(pixel)/d(camera point), then the perturbation R <- exp(w) R, t <- t + v (refine_pose's):
    // dp = w x (R X) + v.
    // Written out in scalars: Eigen's small temporaries here were stored in halves and reloaded
    // whole, a store-forwarding stall per pixel.
    const double iz = 1.0 / p.z();
    const double du0 = camera.fx * iz * fx, du1 = camera.fy * iz * fy;
    const double du2 = -camera.fx * p.x() * iz * iz * fx + -camera.fy * p.y() * iz * iz * fy;
    const double rx = p.x() - pose.t.x(), ry = p.y() - pose.t.y(), rz = p.z() - pose.t.z();  // R X
    double* j = row.jacobian;
    j[0] = ry * du2 - rz * du1;  // du . (w x RX) = w . (RX x du)
    j[1] = rz * du0 - rx * du2;
    j[2] = rx * du1 - ry * du0;
    j[3] = du0, j[4] = du1, j[5] = du2;
    j[kBlur] = -blur_slope;
    j[kAnisotropy] = -anisotropy_slope;
    j[kOffset] = -1;
    j[kSlopeX] = -map.across[i].x() * shade;
    j[kSlopeY] = -map.across[i].y() * shade;
    j[kFalloff] = -map.radial[i] * shade;
    j[kResponse] = response_slope;
    terms.used[i] = 1;
    ++terms.count;
  }
}

// Each used pixel weighted by the residual's spread at its brightness (the noise bands), then the
// robust scale: 1.4826 times the median absolute weighted residual.
double weighted_scale(const SurfaceComponents& components, const PhotometricOptions& options, NoiseBands& bands,
                      MedianFinder& median, std::vector<double>& factor, std::vector<double>& magnitude,
                      PixelTerms& terms) {
  magnitude.clear();
  bands.factors(terms.brightness, terms.raw_residual, terms.used, options.noise_bands, factor);
  for (std::size_t i = 0; i < terms.used.size(); ++i) {
    if (!terms.used[i]) continue;
    const double s = factor[i];
    if (s != 1.0) {
      terms.rows[i].residual *= s;
      for (double& j : terms.rows[i].jacobian) j *= s;
      for (int e = components.first(i); e < components.first(i + 1); ++e) terms.component[e] *= s;
    }
    magnitude.push_back(std::abs(terms.rows[i].residual));
  }
  return std::max(1.4826 * median.of(magnitude), 1e-9);
}

// The weak priors that keep parameters the pixels barely see where they are: a group barely in
// view (the rest: what is behind the marker) keeps its gain near the others'; the gain's slopes
// and fall-off are pulled to zero, so that a marker too small or too flat to show them leaves them
// there; the response's exponent is pulled to its start (in the residuals' own units).
void add_priors(const SurfaceModel& model, const ResponseFrame& frame, const PhotometricOptions& options,
                double sigma, Eigen::MatrixXd& normal, Eigen::VectorXd& gradient) {
  const int groups = static_cast<int>(model.gain.size());
  const double mean_gain = model.gain.mean();
  for (int g = 0; g < groups; ++g) {
    const double damping = 1e-6 * normal.diagonal().head<6>().maxCoeff() + 1e-12;
    normal(kDense + g, kDense + g) += damping;
    gradient(kDense + g) += damping * (model.gain[g] - mean_gain);
  }
  if (frame.fitted) {
    const double weight = sigma * sigma / (options.response_prior_sigma * options.response_prior_sigma);
    normal(kResponse, kResponse) += weight;
    gradient(kResponse) += weight * (model.response - frame.prior);
  }
  for (int index : {kSlopeX, kSlopeY, kFalloff}) {
    const double damping = 1e-6 * normal.diagonal().head<6>().maxCoeff() + 1e-12;
    normal(index, index) += damping;
    gradient(index) += damping * (index == kSlopeX ? model.slope_x : index == kSlopeY ? model.slope_y : model.falloff);
  }
}

// The Huber-weighted RMS residual in the frame's units, unweighted by the noise bands: passes
// against different renders compare by it (render_loop's fits_better).
double fit_rms(const PixelTerms& terms, double huber) {
  double squares = 0;
  for (std::size_t i = 0; i < terms.used.size(); ++i) {
    if (!terms.used[i]) continue;
    const double a = std::abs(terms.rows[i].residual);
    squares += (a <= huber ? 1.0 : huber / a) * terms.raw_residual[i] * terms.raw_residual[i];
  }
  return std::sqrt(squares / terms.count);
}

// The Gauss-Newton step from the normal equations, with the parameters switched off held, and
// again with those held that the step would push beyond their bounds. `normal` is left as solved
// (the pose's covariance is read from it).
Eigen::VectorXd solve_step(const SurfaceModel& model, const ModelBounds& bounds, bool anisotropic,
                           bool gain_gradient, bool fit_response, Eigen::MatrixXd& normal, Eigen::VectorXd& gradient) {
  // A parameter held where it is (at a bound, or switched off): solve for the rest.
  auto hold = [&](int index) {
    normal.row(index).setZero();
    normal.col(index).setZero();
    normal(index, index) = 1;
    gradient(index) = 0;
  };
  if (!anisotropic) hold(kAnisotropy);
  if (!gain_gradient) hold(kSlopeX), hold(kSlopeY), hold(kFalloff);
  if (!fit_response) hold(kResponse);
  Eigen::VectorXd step = normal.ldlt().solve(-gradient);
  const double variance = model.variance, anisotropy = model.anisotropy, response = model.response;
  const bool blur_bound =
      (variance <= 0 && step(kBlur) < 0) || (variance >= bounds.max_variance && step(kBlur) > 0);
  const bool anisotropy_bound = (anisotropy <= -bounds.max_anisotropy && step(kAnisotropy) < 0) ||
                                (anisotropy >= bounds.max_anisotropy && step(kAnisotropy) > 0);
  const bool response_bound = (response <= -kMaxResponse && step(kResponse) < 0) ||
                              (response >= kMaxResponse && step(kResponse) > 0);
  if (blur_bound || anisotropy_bound || response_bound) {
    if (blur_bound) hold(kBlur);
    if (anisotropy_bound) hold(kAnisotropy);
    if (response_bound) hold(kResponse);
    step = normal.ldlt().solve(-gradient);
  }
  return step;
}

// Applies a step to the model (the blur and anisotropy clamped to their bounds, the exponent
// kept short, the frame moved to the new exponent); true where it has converged: no marker pixel
// moved by tolerance_px, and the blur and exponent barely changed.
bool apply_step(const Eigen::VectorXd& step, const MarkerSurface& surface, const geometry::Camera& camera,
                const ModelBounds& bounds, const PhotometricOptions& options, ResponseFrame& frame,
                SurfaceModel& model) {
  const int groups = static_cast<int>(model.gain.size());
  const geometry::Pose& pose = model.pose;
  const Eigen::Matrix3d dR = geometry::rotation_from_vector(step.head<3>());
  const geometry::Pose next{dR * pose.R, pose.t + step.segment<3>(3)};
  double moved = 0;
  for (std::size_t i = 0; i < surface.size(); i += 8) {
    const Eigen::Vector3d a = pose * surface.marker_xyz[i], b = next * surface.marker_xyz[i];
    if (a.z() > 0 && b.z() > 0) moved = std::max(moved, (project(camera, a) - project(camera, b)).norm());
  }
  const double next_variance = std::clamp(model.variance + step(kBlur), 0.0, bounds.max_variance);
  const double next_anisotropy =
      std::clamp(model.anisotropy + step(kAnisotropy), -bounds.max_anisotropy, bounds.max_anisotropy);
  model.pose = next;
  model.offset += step(kOffset);
  model.slope_x += step(kSlopeX);
  model.slope_y += step(kSlopeY);
  model.falloff += step(kFalloff);
  const double next_response = ResponseFrame::stepped(model.response, step(kResponse));
  model.gain += step.tail(groups);
  const bool converged = moved < options.tolerance_px && std::abs(next_variance - model.variance) < 1e-3 &&
                         std::abs(next_anisotropy - model.anisotropy) < 1e-3 &&
                         std::abs(next_response - model.response) < kResponseTolerance;
  frame.update(model.response, next_response);
  model.response = next_response;
  model.variance = next_variance;
  model.anisotropy = next_anisotropy;
  return converged;
}

// The alignment's acceptance: the marker stays within max_shift_px of its start, and the model
// explains the frame (a flat, black or unrelated picture fits with a zero gain). Sets shift_px;
// empty where accepted, else why not.
std::string acceptance(const MarkerSurface& surface, SurfaceComponents& components, const geometry::Camera& camera,
                       const FrameWindow& w, const GainMap& map, const SurfaceModel& model, const PixelTerms& terms,
                       const PhotometricOptions& options, double& shift_px) {
  for (std::size_t i = 0; i < surface.size(); ++i) {
    const Eigen::Vector3d c = model.pose * surface.marker_xyz[i];
    if (c.z() > 0) shift_px = std::max(shift_px, (project(camera, c) - w.start[i]).norm());
  }
  if (shift_px > options.max_shift_px)
    return "the alignment moved the marker " + std::to_string(shift_px) + " px from its start";
  components.set_variance(model.variance);
  double sm = 0, sf = 0, smm = 0, sff = 0, smf = 0;
  int m = 0;
  for (std::size_t i = 0; i < surface.size(); ++i) {
    if (!terms.used[i]) continue;
    double shade = 0;
    for (int e = components.first(i); e < components.first(i + 1); ++e) {
      const Component c = components.at(e);
      shade += model.gain[components.group(e)] * (c.value + model.anisotropy * c.anisotropy);
    }
    const double value = model.offset + model.spread(map.across[i], map.radial[i]) * shade;
    const double f = value + terms.raw_residual[i];
    sm += value, sf += f, smm += value * value, sff += f * f, smf += value * f, ++m;
  }
  const double vm = smm - sm * sm / m, vf = sff - sf * sf / m;
  const double correlation = vm > 0 && vf > 0 ? (smf - sm * sf / m) / std::sqrt(vm * vf) : 0.0;
  if (correlation < options.min_correlation)
    return "the frame does not look like the marker where it should be (correlation " + std::to_string(correlation) +
           ")";
  return {};
}

// Marginal covariance of the pose (brightness and blur integrated out), degrees and mm: the
// residuals of neighbouring pixels are correlated by the smoothing, so the fit's sigma^2 is scaled
// by the smoothing kernel's noise-equivalent area.
Eigen::Matrix<double, 6, 6> pose_covariance(const Eigen::MatrixXd& normal, const PixelTerms& terms,
                                            double smoothing_sigma_px) {
  const int parameters = static_cast<int>(normal.rows());
  const Eigen::MatrixXd inverse = normal.inverse();
  const double noise_area = 4 * kPi * smoothing_sigma_px * smoothing_sigma_px;
  double fit = 0;
  for (std::size_t i = 0; i < terms.used.size(); ++i)
    if (terms.used[i]) fit += terms.rows[i].residual * terms.rows[i].residual;
  Eigen::Matrix<double, 6, 6> cov =
      fit / std::max(terms.count - parameters, 1) * noise_area * inverse.topLeftCorner<6, 6>();
  const double deg = 180.0 / kPi;
  cov.topRows<3>() *= deg;
  cov.leftCols<3>() *= deg;
  return cov;
}

}  // namespace

PhotometricAlignment align_marker_surface(const MarkerSurface& surface, const GrayImage& frame,
                                          const geometry::Camera& camera, const geometry::Pose& initial,
                                          const PhotometricOptions& options) {
  PhotometricAlignment out;
  out.pose = initial;
  const std::size_t n = surface.size();
  if (static_cast<int>(n) < options.min_pixels || frame.empty() || surface.levels < 2) {
    out.message = "the reference shows " + std::to_string(n) + " textured marker pixels";
    return out;
  }
  const int groups = surface.groups;
  if (groups > kPhotometricMaxGroups) {
    out.message = "the reference has " + std::to_string(groups) + " brightness groups";
    return out;
  }
  const bool anisotropic = options.anisotropic_blur && surface.anisotropy.size() == surface.values.size();
  SurfaceComponents components(surface, anisotropic);
  FrameWindow window;
  if (!(out.message = frame_window(surface, frame, camera, initial, options, window)).empty()) return out;
  ResponseFrame response_frame(frame, window, surface, options);

  ModelBounds bounds;
  bounds.max_variance = (surface.levels - 1) * surface.blur_step_px2;
  bounds.max_anisotropy = anisotropic ? std::max(options.max_anisotropy_px2, 0.0) : 0.0;
  SurfaceModel model;
  model.pose = initial;
  model.response = response_frame.prior;
  model.variance = std::clamp(options.initial_blur_px * options.initial_blur_px, 0.0, bounds.max_variance);
  model.anisotropy = std::clamp(options.initial_anisotropy_px2, -bounds.max_anisotropy, bounds.max_anisotropy);
  model.gain.resize(groups);
  if (!(out.message = initial_brightness(components, response_frame.image, window, n, options, model)).empty())
    return out;

  const GainMap map(window, camera);
  const int P = kDense + groups;
  PixelTerms terms(n, components.groups().size());
  std::vector<double> factor(n, 1.0), magnitude;
  magnitude.reserve(n);
  NoiseBands noise_bands;
  MedianFinder median;
  Eigen::MatrixXd normal(P, P);
  Eigen::VectorXd gradient(P);
  bool converged = false;
  for (int iteration = 0; iteration < options.max_iterations && !converged; ++iteration) {
    out.iterations = iteration + 1;
    linearise_pixels(surface, components, camera, response_frame, window, map, model, terms);
    if (terms.count < options.min_pixels) {
      out.message = "only " + std::to_string(terms.count) + " textured marker pixels stay in the frame";
      return out;
    }
    const double sigma = weighted_scale(components, options, noise_bands, median, factor, magnitude, terms);
    const double huber = options.huber_k * sigma;  // Huber weights beyond k robust sigmas
    PhotometricNormalEquations sums;
    sums.add(terms.rows.data(), terms.used.data(), n,
             PixelGroups{components.firsts().data(), components.groups().data(), terms.component.data()}, huber);
    sums.assemble(groups, normal, gradient);
    add_priors(model, response_frame, options, sigma, normal, gradient);
    out.rms = fit_rms(terms, huber);
    const Eigen::VectorXd step = solve_step(model, bounds, anisotropic, options.gain_gradient,
                                            response_frame.fitted, normal, gradient);
    if (!step.allFinite()) {
      out.message = "the alignment is degenerate (no texture constrains the pose)";
      return out;
    }
    converged = apply_step(step, surface, camera, bounds, options, response_frame, model);
  }
  if (!converged) {
    out.message = "the alignment did not settle in " + std::to_string(options.max_iterations) + " iterations";
    return out;
  }
  out.message = acceptance(surface, components, camera, window, map, model, terms, options, out.shift_px);
  if (!out.message.empty()) return out;
  out.covariance = pose_covariance(normal, terms, surface.smoothing_sigma_px);
  out.pose = model.pose;
  out.pixels = terms.count;
  out.blur_px = std::sqrt(model.variance);
  out.anisotropy_px2 = model.anisotropy;
  out.gain = model.gain.maxCoeff();  // the brightest face's
  out.offset = model.offset;
  out.gain_slope = Eigen::Vector2d(model.slope_x, model.slope_y);
  out.gain_falloff = model.falloff;
  out.response_exponent = 1 + model.response;
  out.ok = true;
  return out;
}

}  // namespace semtwin::mapping
