#include "mapping/marker_surface_sampling.hpp"

#include <algorithm>
#include <cmath>

#include "mapping/photometric_projection.hpp"
#include "mapping/photometric_smoothing.hpp"

namespace semtwin::mapping::photometric {

bool marker_pixels(int w, int h, const std::vector<std::uint8_t>& marker_mask, const MarkerModel& marker,
                   const geometry::Camera& camera, const geometry::Pose& camera_from_marker, MarkerPixels& out) {
  int x0 = w, y0 = h, x1 = -1, y1 = -1;
  for (const Eigen::Vector3d& corner : marker.corners()) {
    const Eigen::Vector3d c = camera_from_marker * corner;
    if (c.z() <= 0) return false;
    const Eigen::Vector2d px = project(camera, c);
    x0 = std::min(x0, int(std::floor(px.x()))), y0 = std::min(y0, int(std::floor(px.y())));
    x1 = std::max(x1, int(std::ceil(px.x()))), y1 = std::max(y1, int(std::ceil(px.y())));
  }
  x0 = std::clamp(x0, 0, w - 1), x1 = std::clamp(x1, 0, w - 1), y0 = std::clamp(y0, 0, h - 1), y1 = std::clamp(y1, 0, h - 1);
  out.x0 = x0, out.y0 = y0, out.x1 = x1, out.y1 = y1;
  out.support = cv::Mat(h, w, CV_8U, cv::Scalar(0));
  out.xyz = cv::Mat(h, w, CV_64FC3, cv::Scalar(0, 0, 0));
  out.face = cv::Mat(h, w, CV_32S, cv::Scalar(-1));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      if (!marker_mask.empty() && !marker_mask[std::size_t(y) * w + x]) continue;
      const Eigen::Vector2d ideal = camera.ideal_pixel(Eigen::Vector2d(x, y));
      const auto hit = marker.raycast(camera, camera_from_marker, ideal);
      if (!hit) continue;
      out.support.at<std::uint8_t>(y, x) = 255;
      out.xyz.at<cv::Vec3d>(y, x) = cv::Vec3d(hit->point.x(), hit->point.y(), hit->point.z());
      // Face direction (6), on the plate (below its top face, z <= 0) or on a cube (above it).
      out.face.at<int>(y, x) = (hit->point.z() > 1e-9 ? 6 : 0) + 2 * marker.plane_axis(hit->plane) +
                               (marker.plane_sign(hit->plane) > 0 ? 1 : 0);
    }
  return true;
}

int brightness_groups(const MarkerPixels& m, const cv::Mat& inner, std::array<int, 12>& id) {
  std::array<int, 12> count{};
  for (int y = m.y0; y <= m.y1; ++y)
    for (int x = m.x0; x <= m.x1; ++x)
      if (inner.at<std::uint8_t>(y, x) && m.face.at<int>(y, x) >= 0) ++count[m.face.at<int>(y, x)];
  id.fill(-1);
  int groups = 0;
  for (int f = 0; f < 12; ++f)
    if (count[f] >= kMinGroupPixels) id[f] = groups++;
  return groups + 1;
}

std::vector<std::vector<cv::Mat>> blurred_components(const cv::Mat& linear, const cv::Mat& face,
                                                     const std::array<int, 12>& id, int groups,
                                                     const MarkerSurfaceOptions& options) {
  const int rest = groups - 1;
  std::vector<cv::Mat> part(groups);
  for (int g = 0; g < groups; ++g) part[g] = cv::Mat::zeros(linear.rows, linear.cols, CV_32F);
  for (int y = 0; y < linear.rows; ++y)
    for (int x = 0; x < linear.cols; ++x) {
      const int f = face.at<int>(y, x);
      const int g = f >= 0 && id[f] >= 0 ? id[f] : rest;
      part[g].at<float>(y, x) = linear.at<float>(y, x);
    }
  std::vector<std::vector<cv::Mat>> level(options.blur_levels, std::vector<cv::Mat>(groups));
  for (int k = 0; k < options.blur_levels; ++k) {
    const double sigma = std::sqrt(options.smoothing_sigma_px * options.smoothing_sigma_px + k * options.blur_step_px2);
    for (int g = 0; g < groups; ++g) level[k][g] = smoothed(part[g], sigma);
  }
  return level;
}

// Texture is judged on the whole picture at a middle blur, so that the band around each edge that
// a blurrier frame spreads it over is kept too.
void add_textured_pixels(const std::vector<std::vector<cv::Mat>>& level, const MarkerPixels& m, const cv::Mat& inner,
                         const MarkerSurfaceOptions& options, MarkerSurface& surface) {
  const int groups = surface.groups, h = inner.rows, w = inner.cols;
  const int middle = options.blur_levels / 2;
  cv::Mat judge = cv::Mat::zeros(h, w, CV_32F);
  for (int g = 0; g < groups; ++g) judge += level[middle][g];
  std::vector<cv::Point> candidates;
  std::vector<float> gradient;
  for (int y = std::max(m.y0, 1); y <= std::min(m.y1, h - 2); ++y)
    for (int x = std::max(m.x0, 1); x <= std::min(m.x1, w - 2); ++x) {
      if (!inner.at<std::uint8_t>(y, x)) continue;
      const float gx = 0.5f * (judge.at<float>(y, x + 1) - judge.at<float>(y, x - 1));
      const float gy = 0.5f * (judge.at<float>(y + 1, x) - judge.at<float>(y - 1, x));
      candidates.emplace_back(x, y);
      gradient.push_back(std::hypot(gx, gy));
    }
  if (candidates.empty()) return;
  std::vector<float> sorted = gradient;
  const std::size_t p95 = sorted.size() * 95 / 100;
  std::nth_element(sorted.begin(), sorted.begin() + p95, sorted.end());
  const float threshold = static_cast<float>(options.min_gradient_fraction) * sorted[p95];
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (gradient[i] < threshold) continue;
    const cv::Vec3d p = m.xyz.at<cv::Vec3d>(candidates[i]);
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
}

}  // namespace semtwin::mapping::photometric
