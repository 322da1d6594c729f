#include "mapping/photometric_alignment.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "mapping/median_finder.hpp"
#include "mapping/photometric_normal_equations.hpp"
#include "mapping/surface_components.hpp"

namespace semtwin::mapping {

namespace {

constexpr double kPi = 3.14159265358979323846;
// A group's share of a pixel below this (linear radiance) is left out of the model: the far tail
// of the smoothing, which would only cost time.
constexpr float kNegligible = 1e-5f;
// The frame's response correction is fitted as an exponent within 1 -+ this (down to a linear
// camera read through the set-up's gamma 0.45); values below kDarkest are taken as that (the
// logarithm's floor).
constexpr double kMaxResponse = 0.6;
constexpr double kMaxResponseStep = 0.05;
constexpr double kResponseTolerance = 3e-3;  // a fifth of one frame's scatter in the exponent
constexpr float kDarkest = 1e-6f;

// The measured pixel of a camera-frame point (distortion applied), nullopt-like via z <= 0.
Eigen::Vector2d project(const geometry::Camera& camera, const Eigen::Vector3d& c) {
  return camera.pixel(camera.distort(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z())));
}

// Keys' cubic convolution weights (a = -1/2) for a fractional offset f in [0, 1).
inline void cubic_weights(float f, float w[4]) {
  const float f2 = f * f, f3 = f2 * f;
  w[0] = -0.5f * f3 + f2 - 0.5f * f;
  w[1] = 1.5f * f3 - 2.5f * f2 + 1.0f;
  w[2] = -1.5f * f3 + 2.0f * f2 + 0.5f * f;
  w[3] = 0.5f * f3 - 0.5f * f2;
}

// The derivatives of those weights in f.
inline void cubic_slopes(float f, float w[4]) {
  const float f2 = f * f;
  w[0] = -1.5f * f2 + 2.0f * f - 0.5f;
  w[1] = 4.5f * f2 - 5.0f * f;
  w[2] = -4.5f * f2 + 4.0f * f + 0.5f;
  w[3] = 1.5f * f2 - f;
}

// Bicubic sample of a float image at (x, y); false where the 4x4 support leaves the image.
// Bilinear interpolation would blur the frame by f(1 - f) px^2 along each axis, differently
// with each sub-pixel offset: an anisotropic blur that the alignment reads as a change of scale
// (40 um of depth for half a pixel of shift); the smoothed images are band-limited enough for
// cubic convolution to be near-exact.
bool in_support(const cv::Mat& image, double x, double y) {
  return x >= 1 && y >= 1 && x < image.cols - 2 && y < image.rows - 2;
}

bool sample(const cv::Mat& image, double x, double y, float& out) {
  if (!in_support(image, x, y)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  float wx[4], wy[4];
  cubic_weights(static_cast<float>(x - x0), wx);
  cubic_weights(static_cast<float>(y - y0), wy);
  float sum = 0;
  for (int j = 0; j < 4; ++j) {
    const float* r = image.ptr<float>(y0 - 1 + j) + x0 - 1;
    sum += wy[j] * (wx[0] * r[0] + wx[1] * r[1] + wx[2] * r[2] + wx[3] * r[3]);
  }
  out = sum;
  return true;
}

// The same, with the interpolated surface's gradient, in one pass over the 4x4 support.
bool sample_with_gradient(const cv::Mat& image, double x, double y, float& value, float& gx, float& gy) {
  if (!in_support(image, x, y)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  float wx[4], wy[4], sx[4], sy[4];
  cubic_weights(fx, wx);
  cubic_weights(fy, wy);
  cubic_slopes(fx, sx);
  cubic_slopes(fy, sy);
  value = gx = gy = 0;
  for (int j = 0; j < 4; ++j) {
    const float* r = image.ptr<float>(y0 - 1 + j) + x0 - 1;
    const float along = wx[0] * r[0] + wx[1] * r[1] + wx[2] * r[2] + wx[3] * r[3];
    const float slope = sx[0] * r[0] + sx[1] * r[1] + sx[2] * r[2] + sx[3] * r[3];
    value += wy[j] * along;
    gx += wy[j] * slope;
    gy += sy[j] * along;
  }
  return true;
}

cv::Mat smoothed(const cv::Mat& linear, double sigma) {
  cv::Mat out;
  cv::GaussianBlur(linear, out, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  return out;
}

// The frame's values raised to 1 + e, then smoothed, and the derivative of that in e: the response
// is corrected pixel by pixel before any smoothing, as the camera bent each pixel's radiance after
// its optics blurred it (bending the smoothed picture instead would bend the edges' profiles the
// wrong way round, and read that as depth). Not rescaled (Box and Cox's geometric mean): that
// seeks the power that makes the noise even, which for shot noise is not the camera's curve.
void corrected_frame(const cv::Mat& linear, double e, double sigma, cv::Mat& image, cv::Mat& slope) {
  cv::Mat corrected(linear.size(), CV_32F), derivative(linear.size(), CV_32F);
  for (int y = 0; y < linear.rows; ++y) {
    const float* v = linear.ptr<float>(y);
    float* c = corrected.ptr<float>(y);
    float* d = derivative.ptr<float>(y);
    for (int x = 0; x < linear.cols; ++x) {
      const float value = std::max(v[x], kDarkest), log_value = std::log(value);
      c[x] = e == 0 ? value : std::exp(static_cast<float>(1 + e) * log_value);
      d[x] = c[x] * log_value;
    }
  }
  image = smoothed(corrected, sigma);
  slope = smoothed(derivative, sigma);
}

}  // namespace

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

  // Where the render shows the marker: inside its projected box corners, hit by a pixel's ray,
  // and (with a mask) not hidden behind something else.
  int x0 = w, y0 = h, x1 = -1, y1 = -1;
  for (const Eigen::Vector3d& corner : marker.corners()) {
    const Eigen::Vector3d c = camera_from_marker * corner;
    if (c.z() <= 0) return surface;
    const Eigen::Vector2d px = project(camera, c);
    x0 = std::min(x0, int(std::floor(px.x()))), y0 = std::min(y0, int(std::floor(px.y())));
    x1 = std::max(x1, int(std::ceil(px.x()))), y1 = std::max(y1, int(std::ceil(px.y())));
  }
  x0 = std::clamp(x0, 0, w - 1), x1 = std::clamp(x1, 0, w - 1), y0 = std::clamp(y0, 0, h - 1), y1 = std::clamp(y1, 0, h - 1);
  cv::Mat support(h, w, CV_8U, cv::Scalar(0));
  cv::Mat xyz(h, w, CV_64FC3, cv::Scalar(0, 0, 0));
  cv::Mat face(h, w, CV_32S, cv::Scalar(-1));  // face kind per marker pixel, -1 elsewhere
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      if (!marker_mask.empty() && !marker_mask[std::size_t(y) * w + x]) continue;
      const Eigen::Vector2d ideal = camera.ideal_pixel(Eigen::Vector2d(x, y));
      const auto hit = marker.raycast(camera, camera_from_marker, ideal);
      if (!hit) continue;
      support.at<std::uint8_t>(y, x) = 255;
      xyz.at<cv::Vec3d>(y, x) = cv::Vec3d(hit->point.x(), hit->point.y(), hit->point.z());
      // Face direction (6), on the plate (below its top face, z <= 0) or on a cube (above it).
      face.at<int>(y, x) = (hit->point.z() > 1e-9 ? 6 : 0) + 2 * marker.plane_axis(hit->plane) +
                           (marker.plane_sign(hit->plane) > 0 ? 1 : 0);
    }
  // Two of the widest template blur's sigmas inside, so that nothing behind the marker leaks in.
  if (options.blur_levels < 2 || !(options.blur_step_px2 > 0))
    throw InvalidInput("marker surface: at least 2 blur levels of a positive step are needed");
  const double widest = std::sqrt(options.smoothing_sigma_px * options.smoothing_sigma_px +
                                  (options.blur_levels - 1) * options.blur_step_px2);
  const int inset = static_cast<int>(std::ceil(2 * widest));
  cv::Mat inner;
  cv::erode(support, inner, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * inset + 1, 2 * inset + 1)));

  // Brightness groups: each face kind with enough pixels, and one for the rest of the picture
  // (small faces, and what is behind the marker).
  constexpr int kMinGroupPixels = 50;
  std::array<int, 12> count{}, id{};
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x)
      if (inner.at<std::uint8_t>(y, x) && face.at<int>(y, x) >= 0) ++count[face.at<int>(y, x)];
  id.fill(-1);
  int groups = 0;
  for (int f = 0; f < 12; ++f)
    if (count[f] >= kMinGroupPixels) id[f] = groups++;
  const int rest = groups++;
  // The picture as a sum of one component per group (the pixels of that group, zero elsewhere),
  // each smoothed at every blur level: the frame is then modelled as sum_g gain_g C_g + offset,
  // so a face may change its shade (the illuminator sees it from another angle) without its edges
  // being read as moving.
  const cv::Mat linear = linearised(render, options.render_response);
  std::vector<cv::Mat> part(groups);
  for (int g = 0; g < groups; ++g) part[g] = cv::Mat::zeros(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int f = face.at<int>(y, x);
      const int g = f >= 0 && id[f] >= 0 ? id[f] : rest;
      part[g].at<float>(y, x) = linear.at<float>(y, x);
    }
  std::vector<std::vector<cv::Mat>> level(options.blur_levels, std::vector<cv::Mat>(groups));
  for (int k = 0; k < options.blur_levels; ++k) {
    const double sigma = std::sqrt(options.smoothing_sigma_px * options.smoothing_sigma_px + k * options.blur_step_px2);
    for (int g = 0; g < groups; ++g) level[k][g] = smoothed(part[g], sigma);
  }
  // Texture is judged on the whole picture at a middle blur, so that the band around each edge
  // that a blurrier frame spreads it over is kept too.
  const int middle = options.blur_levels / 2;
  cv::Mat judge = cv::Mat::zeros(h, w, CV_32F);
  for (int g = 0; g < groups; ++g) judge += level[middle][g];
  std::vector<cv::Point> candidates;
  std::vector<float> gradient;
  for (int y = std::max(y0, 1); y <= std::min(y1, h - 2); ++y)
    for (int x = std::max(x0, 1); x <= std::min(x1, w - 2); ++x) {
      if (!inner.at<std::uint8_t>(y, x)) continue;
      const float gx = 0.5f * (judge.at<float>(y, x + 1) - judge.at<float>(y, x - 1));
      const float gy = 0.5f * (judge.at<float>(y + 1, x) - judge.at<float>(y - 1, x));
      candidates.emplace_back(x, y);
      gradient.push_back(std::hypot(gx, gy));
    }
  surface.levels = options.blur_levels;
  surface.blur_step_px2 = options.blur_step_px2;
  surface.groups = groups;
  if (candidates.empty()) return surface;
  std::vector<float> sorted = gradient;
  const std::size_t p95 = sorted.size() * 95 / 100;
  std::nth_element(sorted.begin(), sorted.begin() + p95, sorted.end());
  const float threshold = static_cast<float>(options.min_gradient_fraction) * sorted[p95];
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (gradient[i] < threshold) continue;
    const cv::Vec3d p = xyz.at<cv::Vec3d>(candidates[i]);
    surface.marker_xyz.emplace_back(p[0], p[1], p[2]);
    std::uint32_t active = 0;
    const int x = candidates[i].x, y = candidates[i].y;
    for (int k = 0; k < surface.levels; ++k)
      for (int g = 0; g < groups; ++g) {
        const cv::Mat& l = level[k][g];
        const float v = l.at<float>(y, x);
        // 1/2 (d2/dx2 - d2/dy2) by central differences (the levels are smooth at sigma >= 1 px).
        const float a = 0.5f * (l.at<float>(y, x + 1) + l.at<float>(y, x - 1) - l.at<float>(y + 1, x) - l.at<float>(y - 1, x));
        surface.values.push_back(v);
        surface.anisotropy.push_back(a);
        if (std::abs(v) > kNegligible || std::abs(a) > kNegligible) active |= 1u << g;
      }
    surface.active.push_back(active);
  }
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
  const int levels = surface.levels, groups = surface.groups;
  if (groups > kPhotometricMaxGroups) {
    out.message = "the reference has " + std::to_string(groups) + " brightness groups";
    return out;
  }
  const double max_variance = (levels - 1) * surface.blur_step_px2;
  const bool anisotropic = options.anisotropic_blur && surface.anisotropy.size() == surface.values.size();
  SurfaceComponents components(surface, anisotropic);

  // The part of the frame the marker can reach from the initial pose.
  std::vector<Eigen::Vector2d> start(n);
  double ux0 = 1e18, uy0 = 1e18, ux1 = -1e18, uy1 = -1e18;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d c = initial * surface.marker_xyz[i];
    if (c.z() <= 0) {
      out.message = "the marker is behind the camera";
      return out;
    }
    start[i] = project(camera, c);
    ux0 = std::min(ux0, start[i].x()), uy0 = std::min(uy0, start[i].y());
    ux1 = std::max(ux1, start[i].x()), uy1 = std::max(uy1, start[i].y());
  }
  const double margin = options.max_shift_px + 3 * surface.smoothing_sigma_px + 2;
  const int rx0 = std::clamp(int(std::floor(ux0 - margin)), 0, frame.width());
  const int ry0 = std::clamp(int(std::floor(uy0 - margin)), 0, frame.height());
  const int rx1 = std::clamp(int(std::ceil(ux1 + margin)), 0, frame.width());
  const int ry1 = std::clamp(int(std::ceil(uy1 + margin)), 0, frame.height());
  if (rx1 - rx0 < 8 || ry1 - ry0 < 8) {
    out.message = "the marker is out of the frame";
    return out;
  }
  const cv::Mat frame_linear = linearised(frame, options.frame_response, rx0, ry0, rx1, ry1);
  // The response's exponent beyond the set-up's (the frame's values to the power 1 + response):
  // a wrong gamma leaves the faces' levels to their gains but bends every edge's profile, and
  // bent profiles move the bright cubes' edges in or out together, a change of scale, i.e. of
  // depth (gamma 0.5 where the set-up says 0.45: 0.06 mm along the line of sight).
  const double prior_response = std::clamp(options.initial_response_exponent - 1, -kMaxResponse, kMaxResponse);
  double response = prior_response;
  // A flat frame (black, covered) has no curve to read; it is refused below for its lack of the marker.
  cv::Scalar frame_mean, frame_spread;
  cv::meanStdDev(frame_linear, frame_mean, frame_spread);
  const bool fit_response = options.response_exponent && frame_spread[0] > 1e-4 && options.response_prior_sigma > 0;
  cv::Mat image, image_slope;
  if (fit_response || response != 0) corrected_frame(frame_linear, response, surface.smoothing_sigma_px, image, image_slope);
  else image = smoothed(frame_linear, surface.smoothing_sigma_px);

  double variance = std::clamp(options.initial_blur_px * options.initial_blur_px, 0.0, max_variance);
  const double max_anisotropy = anisotropic ? std::max(options.max_anisotropy_px2, 0.0) : 0.0;
  double anisotropy = std::clamp(options.initial_anisotropy_px2, -max_anisotropy, max_anisotropy);
  // Brightness: one least-squares gain and offset from render to frame at the initial pose, for
  // every group to start from.
  Eigen::VectorXd gain(groups);
  double offset = 0;
  {
    components.set_variance(variance);
    double st = 0, sf = 0, stt = 0, stf = 0;
    int m = 0;
    for (std::size_t i = 0; i < n; ++i) {
      float f;
      if (!sample(image, start[i].x() - rx0, start[i].y() - ry0, f)) continue;
      double t = 0;
      for (int e = components.first(i); e < components.first(i + 1); ++e) t += components.at(e).value;
      st += t, sf += f, stt += t * t, stf += t * f, ++m;
    }
    if (m < options.min_pixels) {
      out.message = "only " + std::to_string(m) + " textured marker pixels fall in the frame";
      return out;
    }
    const double var = stt - st * st / m;
    if (!(var > 1e-12 * m)) {
      out.message = "the reference's marker has no contrast";
      return out;
    }
    gain.setConstant((stf - st * sf / m) / var);
    offset = (sf - gain[0] * st) / m;
  }

  // Parameters: rotation (3, about the camera axes, at the marker), translation (3), blur
  // variance, its anisotropy, offset, the gain's slopes across the frame, its fall-off from the
  // principal point, then one gain per brightness group. The model of a pixel at frame offset
  // (xi, eta) from the marker's centre and rho from the principal point (in units of
  // kSlopeScalePx):  offset + (1 + slope_x xi + slope_y eta + falloff rho^2) S,
  // S = sum_g gain_g C_g. The fall-off is vignetting's leading term: about the image's centre, a
  // marker there sees no slope, only a curvature, which reads as a change of scale just the same.
  constexpr int kBlur = 6, kAnisotropy = 7, kOffset = 8, kSlopeX = 9, kSlopeY = 10, kFalloff = 11, kResponse = 12;
  constexpr int kDense = kPhotometricDense;
  constexpr double kSlopeScalePx = 100;
  const Eigen::Vector2d centre(0.5 * (ux0 + ux1), 0.5 * (uy0 + uy1));
  const Eigen::Vector2d principal(camera.cx, camera.cy);
  // Fixed at the initial projection: the gain's map is the frame's.
  std::vector<Eigen::Vector2d> across(n);
  std::vector<double> radial(n);
  for (std::size_t i = 0; i < n; ++i) {
    across[i] = (start[i] - centre) / kSlopeScalePx;
    radial[i] = ((start[i] - principal) / kSlopeScalePx).squaredNorm();
  }
  double slope_x = 0, slope_y = 0, falloff = 0;
  const int P = kDense + groups;
  // Per pixel, what the weighted sums need once the robust scale is known (the gains' Jacobian
  // is -component, per entry).
  std::vector<PixelLinearisation> rows(n, PixelLinearisation{});
  std::vector<double> component(components.groups().size()), magnitude;
  magnitude.reserve(n);
  std::vector<char> used(n);
  std::vector<double> brightness(n), raw_residual(n), factor(n, 1.0);  // per pixel: model, frame - model
  NoiseBands noise_bands;
  std::vector<Eigen::Vector3d> points(n);  // in the camera, at the iteration's pose
  std::vector<Eigen::Vector2d> pixels(n);  // where they project, in the frame
  MedianFinder median;
  geometry::Pose pose = initial;
  Eigen::MatrixXd normal(P, P);
  Eigen::VectorXd gradient(P);
  int count = 0;
  bool converged = false;
  for (int iteration = 0; iteration < options.max_iterations && !converged; ++iteration) {
    out.iterations = iteration + 1;
    count = 0;
    magnitude.clear();
    components.set_variance(variance);
    // Projections first, in a loop of their own: each is a chain of divisions that the sampling
    // waits on, and in one long loop body the processor could not overlap one pixel's chain with
    // the next pixel's work.
    for (std::size_t i = 0; i < n; ++i) {
      points[i] = pose * surface.marker_xyz[i];
      if (points[i].z() > 0) pixels[i] = project(camera, points[i]);
    }
    for (std::size_t i = 0; i < n; ++i) {
      used[i] = 0;
      const Eigen::Vector3d& p = points[i];
      if (p.z() <= 0) continue;
      const Eigen::Vector2d& u = pixels[i];
      float f, fx, fy;
      const double x = u.x() - rx0, y = u.y() - ry0;
      if (!sample_with_gradient(image, x, y, f, fx, fy)) continue;
      double shade = 0, blur_slope = 0, anisotropy_slope = 0;
      for (int e = components.first(i); e < components.first(i + 1); ++e) {
        const int g = components.group(e);
        Component c = components.at(e);
        // The component blurred further by (anisotropy, -anisotropy) along (x, y), to first order.
        c.value += anisotropy * c.anisotropy;
        shade += gain[g] * c.value;
        blur_slope += gain[g] * c.slope;
        anisotropy_slope += gain[g] * c.anisotropy;
        component[e] = c.value;
      }
      const double spread = 1 + slope_x * across[i].x() + slope_y * across[i].y() + falloff * radial[i];
      const double model = offset + spread * shade;
      for (int e = components.first(i); e < components.first(i + 1); ++e) component[e] *= spread;
      blur_slope *= spread;
      anisotropy_slope *= spread;
      float response_slope = 0;
      if (fit_response) sample(image_slope, x, y, response_slope);
      PixelLinearisation& row = rows[i];
      row.residual = f - model;
      brightness[i] = model;
      raw_residual[i] = row.residual;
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
      j[kSlopeX] = -across[i].x() * shade;
      j[kSlopeY] = -across[i].y() * shade;
      j[kFalloff] = -radial[i] * shade;
      j[kResponse] = response_slope;
      used[i] = 1;
      ++count;
    }
    if (count < options.min_pixels) {
      out.message = "only " + std::to_string(count) + " textured marker pixels stay in the frame";
      return out;
    }
    noise_bands.factors(brightness, raw_residual, used, options.noise_bands, factor);
    for (std::size_t i = 0; i < n; ++i) {
      if (!used[i]) continue;
      const double s = factor[i];
      if (s != 1.0) {
        rows[i].residual *= s;
        for (double& j : rows[i].jacobian) j *= s;
        for (int e = components.first(i); e < components.first(i + 1); ++e) component[e] *= s;
      }
      magnitude.push_back(std::abs(rows[i].residual));
    }
    // Robust scale from the median absolute residual; Huber weights beyond k of it.
    const double sigma = std::max(1.4826 * median.of(magnitude), 1e-9);
    const double k = options.huber_k * sigma;
    PhotometricNormalEquations sums;
    sums.add(rows.data(), used.data(), n, PixelGroups{components.firsts().data(), components.groups().data(), component.data()}, k);
    sums.assemble(groups, normal, gradient);
    // A group barely in view (the rest: what is behind the marker) keeps its gain near the
    // others' rather than wander.
    const double mean_gain = gain.mean();
    for (int g = 0; g < groups; ++g) {
      const double damping = 1e-6 * normal.diagonal().head<6>().maxCoeff() + 1e-12;
      normal(kDense + g, kDense + g) += damping;
      gradient(kDense + g) += damping * (gain[g] - mean_gain);
    }
    // The gain's slopes and fall-off are pulled weakly to zero, so that a marker too small or
    // too flat to show them leaves them there.
    if (fit_response) {
      // The prior, in the residuals' own units.
      const double weight = sigma * sigma / (options.response_prior_sigma * options.response_prior_sigma);
      normal(kResponse, kResponse) += weight;
      gradient(kResponse) += weight * (response - prior_response);
    }
    for (int index : {kSlopeX, kSlopeY, kFalloff}) {
      const double damping = 1e-6 * normal.diagonal().head<6>().maxCoeff() + 1e-12;
      normal(index, index) += damping;
      gradient(index) += damping * (index == kSlopeX ? slope_x : index == kSlopeY ? slope_y : falloff);
    }
    {
      // In the frame's units, unweighted by the noise bands: passes against different renders
      // compare by it (render_loop's fits_better).
      double squares = 0;
      for (std::size_t i = 0; i < n; ++i) {
        if (!used[i]) continue;
        const double a = std::abs(rows[i].residual);
        squares += (a <= k ? 1.0 : k / a) * raw_residual[i] * raw_residual[i];
      }
      out.rms = std::sqrt(squares / count);
    }
    // A parameter held where it is (at a bound, or switched off): solve for the rest.
    auto hold = [&](int index) {
      normal.row(index).setZero();
      normal.col(index).setZero();
      normal(index, index) = 1;
      gradient(index) = 0;
    };
    if (!anisotropic) hold(kAnisotropy);
    if (!options.gain_gradient) hold(kSlopeX), hold(kSlopeY), hold(kFalloff);
    if (!fit_response) hold(kResponse);
    Eigen::VectorXd step = normal.ldlt().solve(-gradient);
    const bool blur_bound = (variance <= 0 && step(kBlur) < 0) || (variance >= max_variance && step(kBlur) > 0);
    const bool anisotropy_bound = (anisotropy <= -max_anisotropy && step(kAnisotropy) < 0) ||
                                  (anisotropy >= max_anisotropy && step(kAnisotropy) > 0);
    const bool response_bound = (response <= -kMaxResponse && step(kResponse) < 0) ||
                                (response >= kMaxResponse && step(kResponse) > 0);
    if (blur_bound || anisotropy_bound || response_bound) {
      if (blur_bound) hold(kBlur);
      if (anisotropy_bound) hold(kAnisotropy);
      if (response_bound) hold(kResponse);
      step = normal.ldlt().solve(-gradient);
    }
    if (!step.allFinite()) {
      out.message = "the alignment is degenerate (no texture constrains the pose)";
      return out;
    }
    const Eigen::Matrix3d dR = geometry::rotation_from_vector(step.head<3>());
    const geometry::Pose next{dR * pose.R, pose.t + step.segment<3>(3)};
    double moved = 0;
    for (std::size_t i = 0; i < n; i += 8) {
      const Eigen::Vector3d a = pose * surface.marker_xyz[i], b = next * surface.marker_xyz[i];
      if (a.z() > 0 && b.z() > 0) moved = std::max(moved, (project(camera, a) - project(camera, b)).norm());
    }
    const double next_variance = std::clamp(variance + step(kBlur), 0.0, max_variance);
    const double next_anisotropy = std::clamp(anisotropy + step(kAnisotropy), -max_anisotropy, max_anisotropy);
    pose = next;
    offset += step(kOffset);
    slope_x += step(kSlopeX);
    slope_y += step(kSlopeY);
    falloff += step(kFalloff);
    // The exponent changes the frame itself, and Gauss-Newton's curvature leaves out how the
    // frame's noise changes with it: on noisy frames long steps swung between the bounds. Kept
    // short; on far noisier frames than a camera's it may still not settle, and the mapper then
    // aligns them with the camera's exponent held.
    const double response_step = std::clamp(step(kResponse), -kMaxResponseStep, kMaxResponseStep);
    const double next_response = std::clamp(response + response_step, -kMaxResponse, kMaxResponse);
    gain += step.tail(groups);
    converged = moved < options.tolerance_px && std::abs(next_variance - variance) < 1e-3 &&
                std::abs(next_anisotropy - anisotropy) < 1e-3 && std::abs(next_response - response) < kResponseTolerance;
    if (fit_response && next_response != response)
      corrected_frame(frame_linear, next_response, surface.smoothing_sigma_px, image, image_slope);
    response = next_response;
    variance = next_variance;
    anisotropy = next_anisotropy;
  }
  if (!converged) {
    out.message = "the alignment did not settle in " + std::to_string(options.max_iterations) + " iterations";
    return out;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d c = pose * surface.marker_xyz[i];
    if (c.z() > 0) out.shift_px = std::max(out.shift_px, (project(camera, c) - start[i]).norm());
  }
  if (out.shift_px > options.max_shift_px) {
    out.message = "the alignment moved the marker " + std::to_string(out.shift_px) + " px from its start";
    return out;
  }
  // The model must explain the frame: a flat, black or unrelated picture fits with a zero gain.
  {
    components.set_variance(variance);
    double sm = 0, sf = 0, smm = 0, sff = 0, smf = 0;
    int m = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!used[i]) continue;
      double shade = 0;
      for (int e = components.first(i); e < components.first(i + 1); ++e) {
        const Component c = components.at(e);
        shade += gain[components.group(e)] * (c.value + anisotropy * c.anisotropy);
      }
      const double model =
          offset + (1 + slope_x * across[i].x() + slope_y * across[i].y() + falloff * radial[i]) * shade;
      const double f = model + raw_residual[i];
      sm += model, sf += f, smm += model * model, sff += f * f, smf += model * f, ++m;
    }
    const double vm = smm - sm * sm / m, vf = sff - sf * sf / m;
    const double correlation = vm > 0 && vf > 0 ? (smf - sm * sf / m) / std::sqrt(vm * vf) : 0.0;
    if (correlation < options.min_correlation) {
      out.message = "the frame does not look like the marker where it should be (correlation " +
                    std::to_string(correlation) + ")";
      return out;
    }
  }
  // Marginal covariance of the pose (brightness and blur integrated out), degrees and mm.
  const Eigen::MatrixXd inverse = normal.inverse();
  const double noise_area = 4 * kPi * surface.smoothing_sigma_px * surface.smoothing_sigma_px;
  double fit = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (used[i]) fit += rows[i].residual * rows[i].residual;
  Eigen::Matrix<double, 6, 6> cov = fit / std::max(count - P, 1) * noise_area * inverse.topLeftCorner<6, 6>();
  const double deg = 180.0 / kPi;
  cov.topRows<3>() *= deg;
  cov.leftCols<3>() *= deg;
  out.covariance = cov;
  out.pose = pose;
  out.pixels = count;
  out.blur_px = std::sqrt(variance);
  out.anisotropy_px2 = anisotropy;
  out.gain = gain.maxCoeff();  // the brightest face's
  out.offset = offset;
  out.gain_slope = Eigen::Vector2d(slope_x, slope_y);
  out.gain_falloff = falloff;
  out.response_exponent = 1 + response;
  out.ok = true;
  return out;
}

}  // namespace semtwin::mapping
