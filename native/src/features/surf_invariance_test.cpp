// Invariance on synthetic warps of a real image (boat img1), whose true homography we make
// ourselves: rotation, scale, brightness / contrast, Gaussian noise. Prints what it measures; the
// floors sit a little under it (docs/surf.md).
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <cstdio>
#include <map>
#include <random>
#include <tuple>
#include <vector>

#include "features/evaluation.hpp"
#include "core/parallel.hpp"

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
  static const GrayImage image = read_gray_image(SEMTWIN_TEST_DATA_DIR "/oxford/boat/img1.png");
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

// One warp: rotation (degrees) and scale about the centre, then gain, offset and noise.
struct Warp {
  double degrees, scale;
  float gain = 1.0f, offset = 0.0f, noise = 0.0f;
  bool operator<(const Warp& o) const {
    return std::tie(degrees, scale, gain, offset, noise) < std::tie(o.degrees, o.scale, o.gain, o.offset, o.noise);
  }
};

const std::vector<double> kRotations = {0.0, 15.0, 30.0, 45.0, 90.0, 135.0, 180.0};
const std::vector<double> kScales = {0.5, 0.7, 1.4, 2.0};
struct Photometric {
  const char* name;
  float gain, offset, noise;
};
const std::vector<Photometric> kPhotometric = {
    {"brighter +40", 1.0f, 40.0f, 0.0f}, {"contrast x0.6", 0.6f, 30.0f, 0.0f}, {"noise sigma 5", 1.0f, 0.0f, 5.0f}};

// Every warp below, measured on first use on all cores (independent, deterministic measurements;
// this only shortens the wall time).
const Outcome& outcome(const Warp& wanted) {
  static const std::map<Warp, Outcome> table = [] {
    std::vector<Warp> warps;
    for (double d : kRotations) warps.push_back({d, 1.0});
    for (double s : kScales) warps.push_back({0.0, s});
    for (const Photometric& p : kPhotometric) warps.push_back({0.0, 1.0, p.gain, p.offset, p.noise});
    std::vector<Outcome> out(warps.size());
    parallel_for(static_cast<int>(warps.size()), 0, [&](int begin, int end) {
      for (int k = begin; k < end; ++k) {
        const Warp& w = warps[k];
        out[k] = measure(rotation_scale(w.degrees, w.scale), w.gain, w.offset, w.noise);
      }
    });
    std::map<Warp, Outcome> t;
    for (std::size_t k = 0; k < warps.size(); ++k) t[warps[k]] = out[k];
    return t;
  }();
  return table.at(wanted);
}

class Rotation : public ::testing::TestWithParam<double> {};
TEST_P(Rotation, StaysRepeatableAndMatchable) {
  const Outcome& o = outcome({GetParam(), 1.0});
  std::printf("rotation %5.1f deg: repeatability %.3f, correct %d, inliers %.2f\n", GetParam(), o.repeatability,
              o.correct, o.inlier_ratio);
  EXPECT_GE(o.repeatability, 0.67);
  EXPECT_GE(o.correct, 1500);
  // 0.84 at 30 and 45 degrees with the 6-layer default (0.87 with Bay's 4): more matches, more of
  // them wrong (docs/surf.md).
  EXPECT_GE(o.inlier_ratio, 0.83);
}
INSTANTIATE_TEST_SUITE_P(Warps, Rotation, ::testing::ValuesIn(kRotations));

// Magnified copies hold no detail at their finest scales (it was never in the original), so many
// of their features have no partner in it: repeatability drops while matching stays good.
struct ScaleCase {
  double scale, min_repeatability;
  int min_correct;
};
class Scale : public ::testing::TestWithParam<ScaleCase> {};
TEST_P(Scale, StaysRepeatableAndMatchable) {
  const ScaleCase c = GetParam();
  const Outcome& o = outcome({0.0, c.scale});
  std::printf("scale %.2f: repeatability %.3f, correct %d, inliers %.2f\n", c.scale, o.repeatability, o.correct,
              o.inlier_ratio);
  EXPECT_GE(o.repeatability, c.min_repeatability);
  EXPECT_GE(o.correct, c.min_correct);
  EXPECT_GE(o.inlier_ratio, 0.80);
}
INSTANTIATE_TEST_SUITE_P(Warps, Scale,
                         ::testing::Values(ScaleCase{0.5, 0.86, 1500}, ScaleCase{0.7, 0.81, 2250},
                                           ScaleCase{1.4, 0.53, 2100}, ScaleCase{2.0, 0.31, 1050}));

TEST(Photometric, BrightnessContrastAndNoise) {
  for (const Photometric& c : kPhotometric) {
    const Outcome& o = outcome({0.0, 1.0, c.gain, c.offset, c.noise});
    std::printf("%s: repeatability %.3f, correct %d, inliers %.2f\n", c.name, o.repeatability, o.correct,
                o.inlier_ratio);
    EXPECT_GE(o.repeatability, 0.90) << c.name;
    EXPECT_GE(o.correct, 3550) << c.name;
    EXPECT_GE(o.inlier_ratio, 0.95) << c.name;
  }
}

}  // namespace
}  // namespace semtwin
