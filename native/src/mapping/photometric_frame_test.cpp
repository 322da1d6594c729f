#include "mapping/photometric_frame.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "image/linear_radiance.hpp"
#include "mapping/photometric_projection.hpp"
#include "mapping/photometric_smoothing.hpp"
#include "mapping/photometric_test_scene.hpp"

namespace semtwin::mapping::photometric {
namespace {

using testing::PhotometricScene;

TEST(PhotometricFrame, TheWindowHoldsTheMarkerAndRoomToMove) {
  const PhotometricScene s;
  const MarkerSurface surface = s.surface();
  const GrayImage frame = s.capture(s.reference, 0.7, 0.004);
  PhotometricOptions options;
  FrameWindow w;
  ASSERT_EQ(frame_window(surface, frame, s.camera, s.reference, options, w), "");
  ASSERT_EQ(w.start.size(), surface.size());
  const double margin = options.max_shift_px + 3 * surface.smoothing_sigma_px + 2;
  for (std::size_t i = 0; i < surface.size(); ++i) {
    EXPECT_EQ(w.start[i], project(s.camera, s.reference * surface.marker_xyz[i]));
    EXPECT_GE(w.start[i].x(), w.ux0);
    EXPECT_LE(w.start[i].x(), w.ux1);
    EXPECT_GE(w.start[i].y(), w.uy0);
    EXPECT_LE(w.start[i].y(), w.uy1);
    EXPECT_LE(w.x0, std::max(0.0, w.start[i].x() - margin));
    EXPECT_GE(w.x1, std::min<double>(frame.width(), w.start[i].x() + margin));
    EXPECT_LE(w.y0, std::max(0.0, w.start[i].y() - margin));
    EXPECT_GE(w.y1, std::min<double>(frame.height(), w.start[i].y() + margin));
  }
}

TEST(PhotometricFrame, NoWindowBehindTheCameraOrOutOfTheFrame) {
  const PhotometricScene s;
  const MarkerSurface surface = s.surface();
  const GrayImage frame = s.capture(s.reference, 0.7, 0.004);
  FrameWindow w;
  geometry::Pose behind = s.reference;
  behind.t.z() = -behind.t.z();
  EXPECT_EQ(frame_window(surface, frame, s.camera, behind, {}, w), "the marker is behind the camera");
  geometry::Pose away = s.reference;
  away.t.x() += 200;
  w = {};
  EXPECT_EQ(frame_window(surface, frame, s.camera, away, {}, w), "the marker is out of the frame");
  EXPECT_GE(w.x0, 0);
  EXPECT_LE(w.x1, frame.width());  // clamped all the same
}

TEST(PhotometricFrame, TheResponseFrameIsTheWindowLinearisedCorrectedAndSmoothed) {
  const PhotometricScene s;
  const MarkerSurface surface = s.surface();
  const GrayImage frame = s.capture(s.reference, 0.7, 0.004);
  PhotometricOptions options = testing::gamma_camera();
  FrameWindow w;
  ASSERT_EQ(frame_window(surface, frame, s.camera, s.reference, options, w), "");
  const cv::Mat linear = linearised(frame, options.frame_response, w.x0, w.y0, w.x1, w.y1);
  ASSERT_EQ(linear.cols, w.x1 - w.x0);
  ASSERT_EQ(linear.rows, w.y1 - w.y0);

  // The set-up's curve alone: the window linearised and smoothed.
  options.response_exponent = false;
  const ResponseFrame held(frame, w, surface, options);
  EXPECT_FALSE(held.fitted);
  EXPECT_EQ(held.prior, 0.0);
  EXPECT_EQ(cv::norm(held.image, smoothed(linear, surface.smoothing_sigma_px), cv::NORM_INF), 0.0);

  // Fitted from a start of 1.1: at 0.1 beyond the set-up's, with the slope in the exponent.
  options.response_exponent = true;
  options.initial_response_exponent = 1.1;
  ResponseFrame fitted(frame, w, surface, options);
  EXPECT_TRUE(fitted.fitted);
  EXPECT_NEAR(fitted.prior, 0.1, 1e-12);
  cv::Mat image, slope;
  corrected_frame(linear, fitted.prior, surface.smoothing_sigma_px, image, slope);
  EXPECT_EQ(cv::norm(fitted.image, image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fitted.slope, slope, cv::NORM_INF), 0.0);
  // Moved to another exponent, it is that exponent's frame.
  fitted.update(fitted.prior, 0.3);
  corrected_frame(linear, 0.3, surface.smoothing_sigma_px, image, slope);
  EXPECT_EQ(cv::norm(fitted.image, image, cv::NORM_INF), 0.0);

  // A start beyond the bounds starts at the bound; a black frame has no curve to fit.
  options.initial_response_exponent = 3;
  const GrayImage black(frame.width(), frame.height(), 0.0f);
  const ResponseFrame flat(black, w, surface, options);
  EXPECT_EQ(flat.prior, kMaxResponse);
  EXPECT_FALSE(flat.fitted);
}

TEST(PhotometricFrame, TheExponentMovesInShortStepsWithinItsBounds) {
  EXPECT_EQ(ResponseFrame::stepped(0.1, 0.02), 0.1 + 0.02);
  EXPECT_EQ(ResponseFrame::stepped(0.1, 0.3), 0.1 + kMaxResponseStep);
  EXPECT_EQ(ResponseFrame::stepped(0.1, -0.3), 0.1 - kMaxResponseStep);
  EXPECT_EQ(ResponseFrame::stepped(kMaxResponse - 0.01, 0.04), kMaxResponse);
  EXPECT_EQ(ResponseFrame::stepped(-kMaxResponse, -0.01), -kMaxResponse);
}

TEST(PhotometricFrame, TheGainMapIsTakenFromTheMarkersCentreAndThePrincipalPoint) {
  geometry::Camera camera;
  camera.cx = 200, camera.cy = 150;  // not the marker's centre
  FrameWindow w;
  w.start = {{100, 50}, {300, 250}, {500, 450}};
  w.ux0 = 100, w.uy0 = 50, w.ux1 = 500, w.uy1 = 450;
  const GainMap map(w, camera);
  ASSERT_EQ(map.across.size(), 3u);
  EXPECT_EQ(map.across[0], Eigen::Vector2d(-2, -2));  // in kSlopeScalePx
  EXPECT_EQ(map.across[1], Eigen::Vector2d(0, 0));
  EXPECT_EQ(map.across[2], Eigen::Vector2d(2, 2));
  EXPECT_DOUBLE_EQ(map.radial[0], 2.0);  // (-1, -1) from the principal point
  EXPECT_DOUBLE_EQ(map.radial[1], 2.0);
  EXPECT_DOUBLE_EQ(map.radial[2], 18.0);
}

}  // namespace
}  // namespace semtwin::mapping::photometric
