#include "mapping/photometric_alignment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "geometry/pose.hpp"
#include "image/linear_radiance.hpp"
#include "mapping/photometric_test_scene.hpp"

namespace semtwin::mapping {
namespace {

// The scene and frames of these tests: photometric_test_scene.hpp.
using Scene = testing::PhotometricScene;
using testing::gamma_camera;

TEST(MarkerSurface, KeepsTexturedMarkerPixelsWithTheir3DOnTheBoxes) {
  const Scene s;
  const MarkerSurface surface = s.surface();
  ASSERT_GT(surface.size(), 500u);
  EXPECT_EQ(surface.values.size(), surface.size() * surface.levels * surface.groups);
  for (const Eigen::Vector3d& p : surface.marker_xyz) {
    const Eigen::Vector3d c = s.reference * p;
    const Eigen::Vector2d px = s.camera.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()));
    const auto hit = s.marker.raycast(s.camera, s.reference, px);  // the point is what that pixel sees
    ASSERT_TRUE(hit.has_value());
    EXPECT_LT((hit->point - p).norm(), 1e-6);
  }
  // More blur flattens every pixel's neighbourhood: the last level differs from the first.
  double change = 0;
  for (std::size_t i = 0; i < surface.size(); ++i)
    for (int g = 0; g < surface.groups; ++g)
      change += std::abs(surface.values[((i + 1) * surface.levels - 1) * surface.groups + g] - surface.values[i * surface.levels * surface.groups + g]);
  EXPECT_GT(change / surface.size(), 0.005);
}

TEST(PhotometricAlignment, RecoversThePoseThroughBlurGainAndGamma) {
  const Scene s;
  const MarkerSurface surface = s.surface();
  const geometry::Pose truth = s.moved(0.05, 0.1);
  for (const double blur : {0.0, 0.7, 1.2}) {
    const PhotometricAlignment a = align_marker_surface(surface, s.capture(truth, blur, 0.004), s.camera,
                                                        s.reference, gamma_camera());
    ASSERT_TRUE(a.ok) << a.message;
    const Eigen::Vector3d error = a.pose.t - truth.t;
    // Across the line of sight and along it (the weak direction of a small marker).
    EXPECT_LT(error.head<2>().norm(), 0.003) << "blur " << blur << ": " << error.transpose();
    // The bounds hold the drawing's own limit (its edges move in steps of ~1/8 px), not the method's:
    // on Cycles renders the same alignment is within ~10 um of depth (docs/mapping.md).
    EXPECT_LT(std::abs(error.z()), 0.06) << "blur " << blur << ": " << error.transpose();
    EXPECT_LT(geometry::rotation_angle_deg(a.pose.R, truth.R), 0.05) << "blur " << blur;
    EXPECT_NEAR(a.blur_px, blur, 0.25) << "blur " << blur;
    EXPECT_NEAR(a.gain, 0.8, 0.05);
    EXPECT_GT(a.pixels, 500);
    EXPECT_GT(a.covariance(5, 5), 0);
  }
}

TEST(PhotometricAlignment, ModelsABlurThatIsWiderAlongTheLinesThanAcross) {
  // An analogue camera's line jitter and video bandwidth blur along the lines more than across;
  // an isotropic blur model reads the difference as a change of scale, i.e. of depth.
  const Scene s;
  const MarkerSurface surface = s.surface();
  const geometry::Pose truth = s.moved(0.05, 0.1);
  const GrayImage frame = s.capture(truth, 1.0, 0.002, 3, 0.7);
  PhotometricOptions isotropic = gamma_camera();
  isotropic.anisotropic_blur = false;
  const PhotometricAlignment with = align_marker_surface(surface, frame, s.camera, s.reference, gamma_camera());
  const PhotometricAlignment without = align_marker_surface(surface, frame, s.camera, s.reference, isotropic);
  ASSERT_TRUE(with.ok) << with.message;
  ASSERT_TRUE(without.ok) << without.message;
  EXPECT_NEAR(with.anisotropy_px2, (1.0 - 0.49) / 2, 0.06);
  EXPECT_EQ(without.anisotropy_px2, 0.0);
  const double depth_with = std::abs(with.pose.t.z() - truth.t.z());
  const double depth_without = std::abs(without.pose.t.z() - truth.t.z());
  std::printf("depth error: anisotropic model %.1f um, isotropic %.1f um\n", 1000 * depth_with, 1000 * depth_without);
  EXPECT_LT(depth_with, 0.5 * depth_without);
  EXPECT_LT(depth_with, 0.06);  // the drawing's own limit, as above
}

TEST(PhotometricAlignment, ModelsAGainThatChangesAcrossTheFrame) {
  // A frame 20 % brighter every 100 px to the right (vignetting's slope, far from the centre): a
  // brightness model of one gain per face reads it as a change of scale.
  const Scene s;
  const MarkerSurface surface = s.surface();
  const geometry::Pose truth = s.moved(0.05, 0.1);
  const GrayImage frame = s.capture(truth, 0.7, 0.002, 3, -1, 0.2);
  // One noise level for all pixels: weighted by brightness bands, the slope's error (which grows
  // with brightness) is weighed down too, and this test is of the brightness model alone.
  PhotometricOptions full = gamma_camera();
  full.noise_bands.bands = 1;
  full.response_exponent = false;
  PhotometricOptions faces_only = full;
  faces_only.gain_gradient = false;
  const PhotometricAlignment with = align_marker_surface(surface, frame, s.camera, s.reference, full);
  const PhotometricAlignment without = align_marker_surface(surface, frame, s.camera, s.reference, faces_only);
  ASSERT_TRUE(with.ok) << with.message;
  ASSERT_TRUE(without.ok) << without.message;
  EXPECT_EQ(without.gain_slope.norm(), 0.0);
  EXPECT_NEAR(with.gain_slope.x(), 0.2, 0.05);
  EXPECT_NEAR(with.gain_slope.y(), 0.0, 0.05);
  const double depth_with = std::abs(with.pose.t.z() - truth.t.z());
  const double depth_without = std::abs(without.pose.t.z() - truth.t.z());
  std::printf("depth error: with the gain's slope %.1f um, one gain per face %.1f um (slope %.3f, %.3f)\n",
              1000 * depth_with, 1000 * depth_without, with.gain_slope.x(), with.gain_slope.y());
  EXPECT_LT(depth_with, 0.5 * depth_without);
  EXPECT_LT(depth_with, 0.06);  // the drawing's own limit, as above
}

TEST(PhotometricAlignment, ACameraWhoseGammaIsNotTheSetUpsStillGivesTheDepth) {
  // The set-up says 0.45; the cameras record with 0.35 .. 0.6. Read through the wrong curve, every
  // edge's profile is bent, and the bright cubes' edges move in or out together: depth.
  const Scene s;
  const MarkerSurface surface = s.surface();
  const geometry::Pose truth = s.moved(0.05, 0.1);
  PhotometricOptions fixed = gamma_camera();
  fixed.response_exponent = false;
  std::vector<double> depth_with, depth_without;
  for (const double gamma : {0.35, 0.45, 0.6}) {
    const GrayImage frame = s.capture(truth, 0.7, 0.002, 3, -1, 0, gamma);
    const PhotometricAlignment with = align_marker_surface(surface, frame, s.camera, s.reference, gamma_camera());
    const PhotometricAlignment without = align_marker_surface(surface, frame, s.camera, s.reference, fixed);
    ASSERT_TRUE(with.ok) << with.message;
    ASSERT_TRUE(without.ok) << without.message;
    EXPECT_EQ(without.response_exponent, 1.0);
    // The frame's values read through a curve 0.45 / gamma too steep, undone by about that power.
    EXPECT_NEAR(with.response_exponent, 0.45 / gamma, 0.1) << "gamma " << gamma;
    depth_with.push_back(with.pose.t.z() - truth.t.z());
    depth_without.push_back(without.pose.t.z() - truth.t.z());
    std::printf("gamma %.2f: depth error with the exponent %+.1f um (exponent %.3f), without %+.1f um\n", gamma,
                1000 * depth_with.back(), with.response_exponent, 1000 * depth_without.back());
    EXPECT_LT(std::abs(depth_with.back()), 0.06);  // the drawing's own limit, as above
    EXPECT_LT((with.pose.t - truth.t).head<2>().norm(), 0.003);
  }
  // What matters is that the depth no longer depends on the camera's curve.
  auto range = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end()); };
  EXPECT_LT(range(depth_with), 0.015);
  EXPECT_GT(range(depth_without), 3 * range(depth_with));
}

TEST(PhotometricAlignment, NoisierFramesScatterAsTheCovarianceSays) {
  const Scene s;
  const MarkerSurface surface = s.surface();
  const geometry::Pose truth = s.moved(0.2, 0.3);
  double sum_sq = 0, predicted = 0;
  const int trials = 8;
  // Seven times a camera's noise, on the encoded values: the response's exponent does not settle
  // there (the mapper holds it at the camera's then), and this test is of the covariance.
  PhotometricOptions options = gamma_camera();
  options.response_exponent = false;
  for (int k = 0; k < trials; ++k) {
    const PhotometricAlignment a = align_marker_surface(surface, s.capture(truth, 0.7, 0.03, 10 + k), s.camera,
                                                        s.reference, options);
    ASSERT_TRUE(a.ok) << a.message;
    sum_sq += (a.pose.t - truth.t).squaredNorm();
    predicted += a.covariance.bottomRightCorner<3, 3>().trace();
  }
  // Same order of magnitude: the covariance is a usable confidence, neither 10x too sure nor too shy.
  const double ratio = std::sqrt(sum_sq / predicted);
  EXPECT_GT(ratio, 0.3);
  EXPECT_LT(ratio, 3.0);
}

TEST(PhotometricAlignment, RefusesWhatItCannotAlign) {
  const Scene s;
  const MarkerSurface surface = s.surface();
  const GrayImage black(s.setup.camera.width, s.setup.camera.height, 0.0f);
  PhotometricAlignment a = align_marker_surface(surface, black, s.camera, s.reference, gamma_camera());
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.message.find("does not look like the marker"), std::string::npos) << a.message;
  // The marker predicted far out of the frame.
  geometry::Pose away = s.reference;
  away.t.x() += 200;
  a = align_marker_surface(surface, s.capture(s.reference, 0.7, 0.004), s.camera, away, gamma_camera());
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.message.find("frame"), std::string::npos) << a.message;
  // Started 3 mm off (about 30 px): outside the basin, refused rather than trusted.
  geometry::Pose far = s.reference;
  far.t.x() += 3;
  a = align_marker_surface(surface, s.capture(s.reference, 0.7, 0.004), s.camera, far, gamma_camera());
  EXPECT_FALSE(a.ok);
  EXPECT_FALSE(a.message.empty());
  // An empty template.
  a = align_marker_surface(MarkerSurface{}, s.capture(s.reference, 0.7, 0.004), s.camera, s.reference, gamma_camera());
  EXPECT_FALSE(a.ok);
}

TEST(ToneResponse, DecodesTheEncodingsItKnows) {
  EXPECT_NEAR(ToneResponse::srgb().to_linear(255), 1.0, 1e-12);
  EXPECT_NEAR(ToneResponse::srgb().to_linear(0.5 * 255), 0.214041, 1e-5);  // sRGB 0.5
  EXPECT_NEAR(ToneResponse::power(0.45).to_linear(std::pow(0.2, 0.45) * 255), 0.2, 1e-12);
  EXPECT_THROW(ToneResponse::power(0), InvalidInput);
  GrayImage g(3, 1);
  g.at(0, 0) = 0, g.at(1, 0) = 127.5f, g.at(2, 0) = 255;
  const cv::Mat l = linearised(g, ToneResponse::power(0.5));
  EXPECT_NEAR(l.at<float>(0, 1), 0.25, 1e-4);
  EXPECT_NEAR(l.at<float>(0, 2), 1.0, 1e-6);
}

}  // namespace
}  // namespace semtwin::mapping
