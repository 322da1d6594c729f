#include "mapping/photometric_acceptance.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>

#include "mapping/photometric_test_scene.hpp"

namespace semtwin::mapping::photometric {
namespace {

using testing::PhotometricProblem;
using testing::PhotometricScene;

TEST(PhotometricAcceptance, AcceptsTheMarkerWhereItIs) {
  const PhotometricScene s;
  PhotometricProblem p(s, s.capture(s.reference, 0.7, 0.004), s.reference, testing::gamma_camera());
  p.linearise();
  double shift = 0;
  EXPECT_EQ(acceptance(p.surface, p.components, p.camera, p.window, *p.map, p.model, p.terms, p.options, shift), "");
  EXPECT_EQ(shift, 0.0);  // the model's pose is the start
}

TEST(PhotometricAcceptance, RefusesAFrameThatDoesNotShowTheMarker) {
  // Noise where the marker should be: the model fits it no better than with a zero gain.
  const PhotometricScene s;
  cv::Mat noise(s.setup.camera.height, s.setup.camera.width, CV_32F);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::UNIFORM, 40, 200);
  PhotometricProblem p(s, testing::to_gray(noise), s.reference, testing::gamma_camera());
  p.linearise();
  double shift = 0;
  const std::string why =
      acceptance(p.surface, p.components, p.camera, p.window, *p.map, p.model, p.terms, p.options, shift);
  EXPECT_NE(why.find("does not look like the marker"), std::string::npos) << why;
  // The same frame is accepted by a bar low enough: it is the correlation that refuses it.
  PhotometricOptions lenient = p.options;
  lenient.min_correlation = -1;
  EXPECT_EQ(acceptance(p.surface, p.components, p.camera, p.window, *p.map, p.model, p.terms, lenient, shift), "");
}

TEST(PhotometricAcceptance, RefusesAFitThatMovedTheMarkerTooFar) {
  const PhotometricScene s;
  PhotometricProblem p(s, s.capture(s.reference, 0.7, 0.004), s.reference, testing::gamma_camera());
  p.linearise();
  // 0.4 mm across the line of sight at about 100 mm: some 4 px, beyond max_shift_px = 3.
  p.model.pose.t.x() += 0.4;
  double shift = 0;
  const std::string why =
      acceptance(p.surface, p.components, p.camera, p.window, *p.map, p.model, p.terms, p.options, shift);
  EXPECT_NE(why.find("moved the marker"), std::string::npos) << why;
  EXPECT_GT(shift, p.options.max_shift_px);
  EXPECT_NEAR(shift, 0.4 * s.camera.fx / p.model.pose.t.z(), 0.5);
  PhotometricOptions wide = p.options;
  wide.max_shift_px = 6;
  shift = 0;
  EXPECT_EQ(acceptance(p.surface, p.components, p.camera, p.window, *p.map, p.model, p.terms, wide, shift).find("moved"),
            std::string::npos);
}

// Terms of n used pixels with residuals r (weighted and raw alike).
PixelTerms terms_of(const std::vector<double>& r) {
  PixelTerms terms(r.size(), 0);
  for (std::size_t i = 0; i < r.size(); ++i) {
    terms.rows[i].residual = terms.raw_residual[i] = r[i];
    terms.used[i] = 1;
  }
  terms.count = static_cast<int>(r.size());
  return terms;
}

TEST(PhotometricAcceptance, ThePosesCovarianceIsTheFitsVarianceOverTheInformation) {
  const int parameters = 16;
  Eigen::MatrixXd normal = Eigen::MatrixXd::Identity(parameters, parameters);
  normal.diagonal().head<6>() << 4, 4, 4, 100, 100, 25;
  std::vector<double> r(116);
  for (std::size_t i = 0; i < r.size(); ++i) r[i] = (i % 2 ? 0.01 : -0.01) * (1 + 0.1 * (i % 5));
  double squares = 0;
  for (double v : r) squares += v * v;
  const double sigma = 1.0, area = 4 * M_PI * sigma * sigma;
  const double variance = squares / (116 - parameters);  // per degree of freedom
  const double deg = 180 / M_PI;
  const Eigen::Matrix<double, 6, 6> cov = pose_covariance(normal, terms_of(r), sigma);
  EXPECT_NEAR(cov(0, 0), variance * area / 4 * deg * deg, 1e-15);  // rotation: degrees
  EXPECT_NEAR(cov(3, 3), variance * area / 100, 1e-15);           // translation: mm
  EXPECT_NEAR(cov(5, 5), variance * area / 25, 1e-15);
  EXPECT_EQ(cov(0, 3), 0.0);
  // Twice the residuals: four times the covariance; twice the smoothing: four times the area.
  std::vector<double> twice = r;
  for (double& v : twice) v *= 2;
  EXPECT_NEAR(pose_covariance(normal, terms_of(twice), sigma)(3, 3), 4 * cov(3, 3), 1e-15);
  EXPECT_NEAR(pose_covariance(normal, terms_of(r), 2 * sigma)(3, 3), 4 * cov(3, 3), 1e-15);
  // Pixels not used do not count, in the sum nor in the degrees of freedom.
  PixelTerms some = terms_of(twice);
  some.used[0] = 0, some.count -= 1;
  some.rows[0].residual = 1e3;
  const double squares_left = 4 * (squares - r[0] * r[0]);
  EXPECT_NEAR(pose_covariance(normal, some, sigma)(3, 3), squares_left / (115 - parameters) * area / 100, 1e-15);
  // A coupling between the pose and the rest widens the pose's marginal variance.
  normal(3, 6) = normal(6, 3) = 0.9;
  EXPECT_GT(pose_covariance(normal, terms_of(r), sigma)(3, 3), cov(3, 3));
}

}  // namespace
}  // namespace semtwin::mapping::photometric
