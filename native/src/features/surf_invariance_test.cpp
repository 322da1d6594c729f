// Invariance on synthetic warps of a real image (boat img1), whose true homography we make
// ourselves: rotation, scale, brightness / contrast, Gaussian noise. Prints what it measures; the
// floors sit a little under it (docs/surf.md).
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <cstdio>
#include <random>

#include "features/evaluation.hpp"

namespace semtwin {
namespace {

GrayImage from_mat(const cv::Mat& m) {
  cv::Mat f;
  m.convertTo(f, CV_32F);
  GrayImage image(f.cols, f.rows);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) image.at(x, y) = std::min(255.0f, std::max(0.0f, f.at<float>(y, x)));
  return image;
}

const GrayImage& boat() {
  static const GrayImage image = read_gray_image(SEMTWIN_SOURCE_DIR "/../shared/data/oxford/boat/img1.png");
  return image;
}

struct Outcome {
  double repeatability;
  int correct;
  double inlier_ratio;
};

// Warps with the 2x3 affine `a` (x_2 = a x_1) into an image of the same size, then measures.
Outcome measure(const cv::Mat& a, float gain = 1.0f, float offset = 0.0f, float noise = 0.0f) {
  const GrayImage& one = boat();
  cv::Mat src = to_mat(one), warped;
  cv::warpAffine(src, warped, a, src.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat f;
  warped.convertTo(f, CV_32F, gain, offset);
  if (noise > 0) {
    cv::Mat n(f.size(), CV_32F);
    cv::RNG rng(12345);
    rng.fill(n, cv::RNG::NORMAL, 0.0, noise);
    f += n;
  }
  const GrayImage two = from_mat(f);
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) h(r, c) = a.at<double>(r, c);
  static const SurfFeatures f1 = detect_and_describe(one);  // the same original for every case
  const SurfFeatures f2 = detect_and_describe(two);
  MatchOptions o;
  o.mutual = false;
  std::vector<Match> m = match_descriptors(f1, f2, o);
  Outcome out;
  out.repeatability = repeatability(one, two, h, f1.features, f2.features);
  out.correct = correct_matches(f1.features, f2.features, m, h);
  out.inlier_ratio = m.empty() ? 0.0 : static_cast<double>(out.correct) / m.size();
  return out;
}

cv::Mat rotation_scale(double degrees, double scale) {
  return cv::getRotationMatrix2D(cv::Point2f(424.5f, 339.5f), degrees, scale);
}

class Rotation : public ::testing::TestWithParam<double> {};
TEST_P(Rotation, StaysRepeatableAndMatchable) {
  const Outcome o = measure(rotation_scale(GetParam(), 1.0));
  std::printf("rotation %5.1f deg: repeatability %.3f, correct %d, inliers %.2f\n", GetParam(), o.repeatability,
              o.correct, o.inlier_ratio);
  EXPECT_GE(o.repeatability, 0.65);
  EXPECT_GE(o.correct, 1400);
  EXPECT_GE(o.inlier_ratio, 0.85);
}
INSTANTIATE_TEST_SUITE_P(Warps, Rotation, ::testing::Values(0.0, 15.0, 30.0, 45.0, 90.0, 135.0, 180.0));

// Magnified copies hold no detail at their finest scales (it was never in the original), so many
// of their features have no partner in it: repeatability drops while matching stays good.
struct ScaleCase {
  double scale, min_repeatability;
  int min_correct;
};
class Scale : public ::testing::TestWithParam<ScaleCase> {};
TEST_P(Scale, StaysRepeatableAndMatchable) {
  const ScaleCase c = GetParam();
  const Outcome o = measure(rotation_scale(0.0, c.scale));
  std::printf("scale %.2f: repeatability %.3f, correct %d, inliers %.2f\n", c.scale, o.repeatability, o.correct,
              o.inlier_ratio);
  EXPECT_GE(o.repeatability, c.min_repeatability);
  EXPECT_GE(o.correct, c.min_correct);
  EXPECT_GE(o.inlier_ratio, 0.80);
}
INSTANTIATE_TEST_SUITE_P(Warps, Scale,
                         ::testing::Values(ScaleCase{0.5, 0.73, 880}, ScaleCase{0.7, 0.73, 1550},
                                           ScaleCase{1.4, 0.46, 1600}, ScaleCase{2.0, 0.24, 800}));

TEST(Photometric, BrightnessContrastAndNoise) {
  const cv::Mat identity = rotation_scale(0.0, 1.0);
  struct Case {
    const char* name;
    float gain, offset, noise;
  };
  for (const Case c : {Case{"brighter +40", 1.0f, 40.0f, 0.0f}, Case{"contrast x0.6", 0.6f, 30.0f, 0.0f},
                       Case{"noise sigma 5", 1.0f, 0.0f, 5.0f}}) {
    const Outcome o = measure(identity, c.gain, c.offset, c.noise);
    std::printf("%s: repeatability %.3f, correct %d, inliers %.2f\n", c.name, o.repeatability, o.correct,
                o.inlier_ratio);
    EXPECT_GE(o.repeatability, 0.90) << c.name;
    EXPECT_GE(o.correct, 3200) << c.name;
    EXPECT_GE(o.inlier_ratio, 0.95) << c.name;
  }
}

}  // namespace
}  // namespace semtwin
