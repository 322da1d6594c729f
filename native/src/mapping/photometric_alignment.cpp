#include "mapping/photometric_alignment.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "image/linear_radiance.hpp"
#include "mapping/marker_surface_sampling.hpp"
#include "mapping/median_finder.hpp"
#include "mapping/photometric_frame.hpp"
#include "mapping/photometric_model.hpp"
#include "mapping/photometric_normal_equations.hpp"
#include "mapping/photometric_step.hpp"
#include "mapping/photometric_projection.hpp"
#include "mapping/surface_components.hpp"

namespace semtwin::mapping {

namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

// The step's units (marker_surface_sampling.hpp, photometric_frame.hpp, photometric_model.hpp,
// photometric_step.hpp, ...).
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

  const ModelBounds bounds = model_bounds(surface, options, anisotropic);
  SurfaceModel model = starting_model(initial, bounds, response_frame, options, groups);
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
