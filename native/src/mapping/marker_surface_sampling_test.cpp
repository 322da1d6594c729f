#include "mapping/marker_surface_sampling.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "image/linear_radiance.hpp"
#include "mapping/photometric_smoothing.hpp"
#include "mapping/photometric_test_scene.hpp"

namespace semtwin::mapping::photometric {
namespace {

using testing::PhotometricScene;

TEST(MarkerSurfaceSampling, MarkerPixelsAreWhereTheRaysMeetTheMarker) {
  const PhotometricScene s;
  const testing::Drawing d = s.draw(s.reference);
  const int w = d.image.cols, h = d.image.rows;
  MarkerPixels m;
  ASSERT_TRUE(marker_pixels(w, h, {}, s.marker, s.camera, s.reference, m));
  ASSERT_LT(m.x0, m.x1);
  ASSERT_LT(m.y0, m.y1);
  int hits = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const auto hit = s.marker.raycast(s.camera, s.reference, Eigen::Vector2d(x, y));
      const bool inside = x >= m.x0 && x <= m.x1 && y >= m.y0 && y <= m.y1;
      ASSERT_EQ(m.support.at<std::uint8_t>(y, x) == 255, inside && hit.has_value()) << x << ", " << y;
      if (!inside || !hit) {
        EXPECT_EQ(m.face.at<int>(y, x), -1);
        continue;
      }
      ++hits;
      const cv::Vec3d p = m.xyz.at<cv::Vec3d>(y, x);
      EXPECT_LT((Eigen::Vector3d(p[0], p[1], p[2]) - hit->point).norm(), 1e-12);
      const int face = m.face.at<int>(y, x);
      EXPECT_GE(face, 0);
      EXPECT_LT(face, 12);
      EXPECT_EQ(face % 6, 2 * s.marker.plane_axis(hit->plane) + (s.marker.plane_sign(hit->plane) > 0 ? 1 : 0));
      EXPECT_EQ(face >= 6, hit->point.z() > 1e-9);  // on a cube, above the plate's top face
    }
  EXPECT_GT(hits, 1000);
  // The mask leaves out what it hides.
  std::vector<std::uint8_t> mask(std::size_t(w) * h, 255);
  const int cx = (m.x0 + m.x1) / 2, cy = (m.y0 + m.y1) / 2;
  mask[std::size_t(cy) * w + cx] = 0;
  MarkerPixels masked;
  ASSERT_TRUE(marker_pixels(w, h, mask, s.marker, s.camera, s.reference, masked));
  EXPECT_EQ(masked.support.at<std::uint8_t>(cy, cx), 0);
  EXPECT_EQ(cv::countNonZero(masked.support), cv::countNonZero(m.support) - (m.support.at<std::uint8_t>(cy, cx) ? 1 : 0));
  // A marker behind the camera has no pixels.
  geometry::Pose behind = s.reference;
  behind.t.z() = -behind.t.z();
  EXPECT_FALSE(marker_pixels(w, h, {}, s.marker, s.camera, behind, m));
}

TEST(MarkerSurfaceSampling, AFaceKindNeedsEnoughInnerPixelsForAGroupOfItsOwn) {
  MarkerPixels m;
  m.x0 = 0, m.y0 = 0, m.x1 = 19, m.y1 = 9;
  m.face = cv::Mat(10, 20, CV_32S, cv::Scalar(-1));
  m.face(cv::Rect(0, 0, 6, 10)).setTo(3);    // 60 pixels
  m.face(cv::Rect(6, 0, 4, 10)).setTo(5);    // 40: too few
  m.face(cv::Rect(10, 0, 10, 10)).setTo(8);  // 100, of which only the inner ones count
  cv::Mat inner(10, 20, CV_8U, cv::Scalar(255));
  inner(cv::Rect(10, 0, 10, 6)).setTo(0);  // leaves 40 of face 8 inside
  std::array<int, 12> id{};
  EXPECT_EQ(brightness_groups(m, inner, id), 2);  // face 3, and the rest
  EXPECT_EQ(id[3], 0);
  EXPECT_EQ(id[5], -1);
  EXPECT_EQ(id[8], -1);
  inner.setTo(255);
  EXPECT_EQ(brightness_groups(m, inner, id), 3);
  EXPECT_EQ(id[3], 0);
  EXPECT_EQ(id[8], 1);  // in face order, the rest last
}

TEST(MarkerSurfaceSampling, TheGroupsComponentsAddUpToThePictureAtEveryLevel) {
  const PhotometricScene s;
  const testing::Drawing d = s.draw(s.reference);
  MarkerPixels m;
  ASSERT_TRUE(marker_pixels(d.image.cols, d.image.rows, {}, s.marker, s.camera, s.reference, m));
  std::array<int, 12> id{};
  const int groups = brightness_groups(m, m.support, id);
  ASSERT_GE(groups, 3);
  MarkerSurfaceOptions options;
  options.blur_levels = 4;
  const cv::Mat linear = d.image / 255.0;
  const auto level = blurred_components(linear, m.face, id, groups, options);
  ASSERT_EQ(level.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    ASSERT_EQ(level[k].size(), std::size_t(groups));
    cv::Mat sum = cv::Mat::zeros(linear.size(), CV_32F);
    for (const cv::Mat& c : level[k]) sum += c;
    const double sigma = std::sqrt(1.0 + k * options.blur_step_px2);
    EXPECT_LT(cv::norm(sum, smoothed(linear, sigma), cv::NORM_INF), 1e-5) << "level " << k;
  }
  // A group's component is its own faces' picture: far from them (here: left of the box) it is 0,
  // and the rest (the background) is there.
  const int x = std::max(m.x0 - 20, 0), y = (m.y0 + m.y1) / 2;
  for (int g = 0; g + 1 < groups; ++g) EXPECT_EQ(level[0][g].at<float>(y, x), 0.0f) << g;
  EXPECT_GT(level[0][groups - 1].at<float>(y, x), 0.0f);
}

TEST(MarkerSurfaceSampling, KeepsTheTexturedPixelsWithEveryLevelOfEveryGroup) {
  // One group and the rest over a 40 x 30 box with a vertical edge at x = 20; xyz holds each
  // pixel's own position, so that the kept pixels can be found again.
  const int w = 40, h = 30;
  MarkerPixels m;
  m.x0 = 0, m.y0 = 0, m.x1 = w - 1, m.y1 = h - 1;
  m.xyz = cv::Mat(h, w, CV_64FC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.xyz.at<cv::Vec3d>(y, x) = cv::Vec3d(x, y, 0);
  cv::Mat inner(h, w, CV_8U, cv::Scalar(0));
  inner(cv::Rect(4, 4, w - 8, h - 8)).setTo(255);
  MarkerSurfaceOptions options;
  options.blur_levels = 3;
  std::vector<std::vector<cv::Mat>> level(3);
  for (int k = 0; k < 3; ++k) {
    cv::Mat edge(h, w, CV_32F, cv::Scalar(0.2));
    edge(cv::Rect(w / 2, 0, w / 2, h)).setTo(0.8);
    for (int y = 0; y < h; ++y) edge.row(y) *= 1 + 0.01 * y;  // a slope along y, which the x edge does not have
    level[k] = {smoothed(edge, 1.0 + k), cv::Mat(h, w, CV_32F, cv::Scalar(0))};
  }
  MarkerSurface surface;
  surface.groups = 2, surface.levels = 3;
  add_textured_pixels(level, m, inner, options, surface);
  ASSERT_FALSE(surface.empty());
  ASSERT_EQ(surface.values.size(), surface.size() * 3 * 2);
  ASSERT_EQ(surface.anisotropy.size(), surface.values.size());
  ASSERT_EQ(surface.active.size(), surface.size());
  for (std::size_t i = 0; i < surface.size(); ++i) {
    const int x = int(surface.marker_xyz[i].x()), y = int(surface.marker_xyz[i].y());
    EXPECT_TRUE(inner.at<std::uint8_t>(y, x)) << x << ", " << y;
    EXPECT_LE(std::abs(x - w / 2 + 0.5), 6) << "a flat pixel was kept: " << x;  // the edge's band only
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(surface.values[(i * 3 + k) * 2], level[k][0].at<float>(y, x));
      EXPECT_EQ(surface.values[(i * 3 + k) * 2 + 1], 0.0f);
      EXPECT_EQ(surface.anisotropy[(i * 3 + k) * 2],
                0.5f * (level[k][0].at<float>(y, x + 1) + level[k][0].at<float>(y, x - 1) -
                        level[k][0].at<float>(y + 1, x) - level[k][0].at<float>(y - 1, x)));
    }
    EXPECT_EQ(surface.active[i], 1u);  // the empty rest is no part of it
  }
  // The band around the edge is kept in full on every inner row.
  EXPECT_GE(surface.size(), std::size_t(h - 8) * 4);
}

}  // namespace
}  // namespace semtwin::mapping::photometric
