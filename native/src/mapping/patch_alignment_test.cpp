#include "mapping/patch_alignment.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <vector>

namespace semtwin::mapping {
namespace {

GrayImage gray_of(const cv::Mat& m) {
  cv::Mat f;
  m.convertTo(f, CV_32F);
  GrayImage g(f.cols, f.rows);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) g.at(x, y) = f.at<float>(y, x);
  return g;
}

// A real photograph (Oxford graf), shifted by a known sub-pixel amount with a change of gain and
// black level: the alignment finds the shift.
TEST(PatchAlignment, FindsAKnownSubPixelShiftDespiteGainAndOffset) {
  const cv::Mat img = cv::imread(std::string(SEMTWIN_TEST_DATA_DIR) + "/oxford/graf/img1.png",
                                 cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  // Band-limited, as a camera's optics make it, so that shifting by interpolation is exact enough.
  cv::Mat crop;
  cv::GaussianBlur(img(cv::Rect(300, 200, 120, 120)), crop, cv::Size(0, 0), 1.0);
  const double sx = 1.37, sy = -0.62;
  cv::Mat shifted;
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, sx, 0, 1, sy);
  cv::warpAffine(crop, shifted, m, crop.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
  cv::Mat brighter;
  shifted.convertTo(brighter, CV_32F, 0.8, 20.0);
  const GrayImage a = gray_of(crop), b = gray_of(brighter);
  std::vector<double> errors;
  for (int y = 30; y <= 90; y += 15)
    for (int x = 30; x <= 90; x += 15) {
      const PatchAlignment r = align_patch(a, {x, y}, b, {x + sx + 0.5, y + sy - 0.4});  // guess 0.6 px off
      if (!r.ok) continue;
      const double e = (r.target_px - Eigen::Vector2d(x + sx, y + sy)).norm();
      EXPECT_LT(e, 0.15) << x << "," << y;  // bilinear sampling biases fine texture by a few hundredths
      errors.push_back(e);
    }
  ASSERT_GE(errors.size(), 12u);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.05);
}

TEST(PatchAlignment, FailsRatherThanWanderOnAFlatPatchOrAtTheBorder) {
  const GrayImage flat(64, 64, 100.0f);
  EXPECT_FALSE(align_patch(flat, {32, 32}, flat, {32, 32}).ok);
  GrayImage textured(64, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) textured.at(x, y) = float((x * 37 + y * 91) % 255);
  EXPECT_FALSE(align_patch(textured, {2, 2}, textured, {2, 2}).ok);
}

}  // namespace
}  // namespace semtwin::mapping
