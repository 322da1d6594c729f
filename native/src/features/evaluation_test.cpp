// repeatability() against the peer it reproduces, cv::evaluateFeatureDetector: the same figure to
// the bit, on projected ellipses (a real homography), rotated and scaled circles, and regions that
// coincide (where the one-to-one assignment's ties decide). Fewer features than the Oxford tests
// use, so that OpenCV's all-pairs measurement stays quick; surf_oxford_test and
// surf_invariance_test then use repeatability() on the full sets.
#include "features/evaluation.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <string>

#include "core/error.hpp"

namespace semtwin {
namespace {

GrayImage oxford(const std::string& name) {
  return read_gray_image(std::string(SEMTWIN_TEST_DATA_DIR "/oxford/") + name);
}

// The strongest `count` features (detect_and_describe sorts them by decreasing response).
std::vector<Feature> strongest(const GrayImage& image, std::size_t count) {
  std::vector<Feature> f = detect_and_describe(image).features;
  if (f.size() > count) f.resize(count);
  return f;
}

GrayImage warped(const GrayImage& image, const cv::Mat& affine, float noise) {
  cv::Mat out;
  cv::warpAffine(to_mat(image), out, affine, cv::Size(image.width(), image.height()), cv::INTER_LINEAR,
                 cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat f;
  out.convertTo(f, CV_32F);
  if (noise > 0) {
    cv::Mat n(f.size(), CV_32F);
    cv::RNG rng(7);
    rng.fill(n, cv::RNG::NORMAL, 0.0, noise);
    f += n;
  }
  GrayImage g(f.cols, f.rows);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) g.at(x, y) = std::min(255.0f, std::max(0.0f, f.at<float>(y, x)));
  return g;
}

Eigen::Matrix3d homography_of(const cv::Mat& affine) {
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) h(r, c) = affine.at<double>(r, c);
  return h;
}

TEST(Repeatability, EqualsOpenCVsOnAHomography) {
  const GrayImage a = oxford("graf/img1.png"), b = oxford("graf/img3.png");
  const Eigen::Matrix3d h = read_homography(std::string(SEMTWIN_TEST_DATA_DIR "/oxford/graf/H1to3p"));
  const std::vector<Feature> fa = strongest(a, 700), fb = strongest(b, 700);
  const double ours = repeatability(a, b, h, fa, fb);
  EXPECT_GT(ours, 0.2);
  EXPECT_EQ(ours, repeatability_by_opencv(a, b, h, fa, fb));
}

TEST(Repeatability, EqualsOpenCVsOnRotationsAndScales) {
  const GrayImage a = oxford("boat/img1.png");
  const std::vector<Feature> fa = strongest(a, 600);
  for (const auto& [degrees, scale] : {std::pair{30.0, 1.0}, std::pair{135.0, 0.7}, std::pair{10.0, 1.6}}) {
    const cv::Mat affine = cv::getRotationMatrix2D(cv::Point2f(424.5f, 339.5f), degrees, scale);
    const GrayImage b = warped(a, affine, 0.0f);
    const std::vector<Feature> fb = strongest(b, 600);
    const Eigen::Matrix3d h = homography_of(affine);
    const double ours = repeatability(a, b, h, fa, fb);
    EXPECT_GT(ours, 0.2) << degrees;
    EXPECT_EQ(ours, repeatability_by_opencv(a, b, h, fa, fb)) << degrees << " deg, x" << scale;
  }
}

TEST(Repeatability, EqualsOpenCVsWhereRegionsCoincide) {
  // The same image with a little noise: most regions have a partner in the same place and many
  // overlaps tie, so the order the one-to-one assignment takes them in is tested too.
  const GrayImage a = oxford("boat/img1.png");
  const cv::Mat identity = cv::getRotationMatrix2D(cv::Point2f(0, 0), 0.0, 1.0);
  const GrayImage b = warped(a, identity, 3.0f);
  const std::vector<Feature> fa = strongest(a, 900), fb = strongest(b, 900);
  const Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  const double ours = repeatability(a, b, h, fa, fb);
  EXPECT_GT(ours, 0.8);
  EXPECT_EQ(ours, repeatability_by_opencv(a, b, h, fa, fb));
  EXPECT_EQ(repeatability(a, a, h, fa, fa), 1.0);
}

TEST(Repeatability, NoFeaturesIsAnError) {
  const GrayImage a = oxford("boat/img1.png");
  const std::vector<Feature> fa = strongest(a, 10);
  EXPECT_THROW(repeatability(a, a, Eigen::Matrix3d::Identity(), fa, {}), Error);
  EXPECT_THROW(repeatability(a, a, Eigen::Matrix3d::Identity(), {}, fa), Error);
}

}  // namespace
}  // namespace semtwin
