#include "mapping/photometric_alignment.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "image/linear_radiance.hpp"
#include "mapping/marker_surface_sampling.hpp"
#include "mapping/median_finder.hpp"
#include "mapping/photometric_acceptance.hpp"
#include "mapping/photometric_frame.hpp"
#include "mapping/photometric_model.hpp"
#include "mapping/photometric_normal_equations.hpp"
#include "mapping/photometric_step.hpp"
#include "mapping/surface_components.hpp"

namespace semtwin::mapping {

// The stages, each a unit of its own: marker_surface_sampling.hpp (the template), photometric_frame.hpp
// and photometric_model.hpp (the frame and the model), photometric_step.hpp (Gauss-Newton) and
// photometric_acceptance.hpp (the verdict and the covariance).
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
