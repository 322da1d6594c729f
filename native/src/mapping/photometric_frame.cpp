#include "mapping/photometric_frame.hpp"

#include <algorithm>
#include <cmath>

#include "image/linear_radiance.hpp"
#include "mapping/photometric_projection.hpp"
#include "mapping/photometric_smoothing.hpp"

namespace semtwin::mapping::photometric {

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

ResponseFrame::ResponseFrame(const GrayImage& frame, const FrameWindow& w, const MarkerSurface& surface,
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

double ResponseFrame::stepped(double response, double step) {
  const double response_step = std::clamp(step, -kMaxResponseStep, kMaxResponseStep);
  return std::clamp(response + response_step, -kMaxResponse, kMaxResponse);
}

void ResponseFrame::update(double current, double next) {
  if (fitted && next != current) corrected_frame(linear, next, sigma_px, image, slope);
}

GainMap::GainMap(const FrameWindow& w, const geometry::Camera& camera) : across(w.start.size()), radial(w.start.size()) {
  const Eigen::Vector2d centre(0.5 * (w.ux0 + w.ux1), 0.5 * (w.uy0 + w.uy1));
  const Eigen::Vector2d principal(camera.cx, camera.cy);
  for (std::size_t i = 0; i < w.start.size(); ++i) {
    across[i] = (w.start[i] - centre) / kSlopeScalePx;
    radial[i] = ((w.start[i] - principal) / kSlopeScalePx).squaredNorm();
  }
}

}  // namespace semtwin::mapping::photometric
