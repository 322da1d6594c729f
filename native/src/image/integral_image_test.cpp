#include "image/integral_image.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/error.hpp"
#include "image/test_images.hpp"

namespace semtwin {
namespace {

using test::random_image;

// The slow, obvious sum in the same fixed point.
long long direct_box(const GrayImage& image, int bits, int x0, int y0, int x1, int y1) {
  long long sum = 0;
  for (int y = std::max(0, y0); y < std::min(image.height(), y1); ++y)
    for (int x = std::max(0, x0); x < std::min(image.width(), x1); ++x)
      sum += static_cast<long long>(std::floor(image.at(x, y) * static_cast<float>(1 << bits) + 0.5f));
  return sum;
}

TEST(IntegralImage, BoxSumsEqualDirectSums) {
  GrayImage image = random_image(61, 47, 1);
  IntegralImage integral(image, 6);
  std::mt19937 rng(2);
  std::uniform_int_distribution<int> xs(0, 61), ys(0, 47);
  for (int i = 0; i < 500; ++i) {
    int x0 = xs(rng), x1 = xs(rng), y0 = ys(rng), y1 = ys(rng);
    if (x0 > x1) std::swap(x0, x1);
    if (y0 > y1) std::swap(y0, y1);
    ASSERT_EQ(integral.box(x0, y0, x1, y1), direct_box(image, 6, x0, y0, x1, y1));
  }
}

TEST(IntegralImage, ClampedBoxesCountTheOutsideAsZero) {
  GrayImage image = random_image(20, 10, 3);
  IntegralImage integral(image, 8);
  EXPECT_EQ(integral.box_clamped(-5, -3, 4, 6), direct_box(image, 8, 0, 0, 4, 6));
  EXPECT_EQ(integral.box_clamped(15, 5, 40, 30), direct_box(image, 8, 15, 5, 20, 10));
  EXPECT_EQ(integral.box_clamped(-10, -10, -2, -2), 0);
}

// With a margin the table extends past the borders with the edge pixels repeated; boxes inside the
// image are unchanged, and box_clamped counts only what lies beyond the margin as zero.
TEST(IntegralImage, MarginRepeatsTheEdgePixels) {
  GrayImage image = random_image(20, 10, 4);
  const int margin = 7;
  GrayImage padded(20 + 2 * margin, 10 + 2 * margin);
  for (int y = 0; y < padded.height(); ++y)
    for (int x = 0; x < padded.width(); ++x)
      padded.at(x, y) = image.at(std::clamp(x - margin, 0, 19), std::clamp(y - margin, 0, 9));
  IntegralImage plain(image, 8), extended(image, 8, margin);
  EXPECT_EQ(extended.margin(), margin);
  EXPECT_EQ(extended.width(), 20);
  EXPECT_EQ(extended.box(3, 2, 17, 9), plain.box(3, 2, 17, 9));
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> xs(-margin, 20 + margin), ys(-margin, 10 + margin);
  for (int i = 0; i < 300; ++i) {
    int x0 = xs(rng), x1 = xs(rng), y0 = ys(rng), y1 = ys(rng);
    if (x0 > x1) std::swap(x0, x1);
    if (y0 > y1) std::swap(y0, y1);
    ASSERT_EQ(extended.box(x0, y0, x1, y1), direct_box(padded, 8, x0 + margin, y0 + margin, x1 + margin, y1 + margin));
  }
  EXPECT_EQ(extended.box_clamped(-20, -20, 0, 0), direct_box(padded, 8, 0, 0, margin, margin));
  EXPECT_EQ(extended.box_clamped(-30, -30, -10, -10), 0);
  EXPECT_THROW(IntegralImage(image, 8, -1), InvalidInput);
}

// A white 3000 x 3000 image at 8 fraction bits totals 5.9e11, far past 2^32: the table wraps around
// many times, yet every box whose own sum fits in 31 bits comes out exact.
TEST(IntegralImage, WrapAroundLeavesBoxSumsExact) {
  GrayImage image(3000, 3000, 255.0f);
  image.at(2990, 2995) = 0.0f;
  IntegralImage integral(image, 8);
  EXPECT_EQ(integral.box(2900, 2900, 3000, 3000), 255LL * 256 * (100 * 100 - 1));
  EXPECT_EQ(integral.box(0, 0, 150, 150), 255LL * 256 * 150 * 150);
}

TEST(IntegralImage, FractionBitsKeepTheLargestBoxInRange) {
  for (double area : {81.0, 1e4, 38025.0 * 2, 1e6}) {
    const int bits = IntegralImage::fraction_bits_for(area);
    EXPECT_LE(255.0 * area * std::ldexp(1.0, bits), 2147483647.0);
    if (bits < 8) EXPECT_GT(255.0 * area * std::ldexp(1.0, bits + 1), 2147483647.0);
  }
  EXPECT_EQ(IntegralImage::fraction_bits_for(81.0), 8);
}

TEST(IntegralImage, RefusesBadArguments) {
  EXPECT_THROW(IntegralImage(GrayImage(), 4), InvalidInput);
  EXPECT_THROW(IntegralImage(GrayImage(4, 4), 9), InvalidInput);
}

}  // namespace
}  // namespace semtwin
