#include "image/gray_image.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace semtwin {
namespace {

TEST(GrayImage, ConvertsEachDepthToTheEightBitScale) {
  const std::uint8_t u8[] = {0, 128, 255, 7};
  const std::uint16_t u16[] = {0, 257 * 128, 65535, 257 * 7};
  const float f32[] = {0.0f, 128.0f / 255.0f, 1.0f, 7.0f / 255.0f};
  GrayImage a = GrayImage::from_uint8(u8, 2, 2);
  GrayImage b = GrayImage::from_uint16(u16, 2, 2);
  GrayImage c = GrayImage::from_float32(f32, 2, 2);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 2; ++x) {
      EXPECT_FLOAT_EQ(a.at(x, y), u8[y * 2 + x]);
      EXPECT_NEAR(b.at(x, y), u8[y * 2 + x], 1e-4);
      EXPECT_NEAR(c.at(x, y), u8[y * 2 + x], 1e-4);
    }
  }
}

TEST(GrayImage, HonoursRowStride) {
  const std::uint8_t pixels[] = {1, 2, 99, 3, 4, 99};
  GrayImage image = GrayImage::from_uint8(pixels, 2, 2, 3);
  EXPECT_EQ(image.at(0, 1), 3.0f);
  EXPECT_EQ(image.at(1, 1), 4.0f);
}

TEST(GrayImage, ClampsFloatHighlightsAndRefusesNaN) {
  const float bright[] = {-0.5f, 2.0f};
  GrayImage image = GrayImage::from_float32(bright, 2, 1);
  EXPECT_EQ(image.at(0, 0), 0.0f);
  EXPECT_EQ(image.at(1, 0), 255.0f);
  const float bad[] = {0.1f, std::numeric_limits<float>::quiet_NaN()};
  EXPECT_THROW(GrayImage::from_float32(bad, 2, 1), InvalidInput);
  const float inf[] = {std::numeric_limits<float>::infinity()};
  EXPECT_THROW(GrayImage::from_float32(inf, 1, 1), InvalidInput);
}

TEST(GrayImage, RefusesEmptyImages) {
  const std::uint8_t pixel = 0;
  EXPECT_THROW(GrayImage::from_uint8(&pixel, 0, 1), InvalidInput);
  EXPECT_THROW(GrayImage::from_uint8(&pixel, 1, 0), InvalidInput);
  EXPECT_THROW(GrayImage::from_uint8(&pixel, 2, 1, 1), InvalidInput);
}

TEST(GrayImage, ReadsPngThroughOpenImageIO) {
  GrayImage image = read_gray_image(SEMTWIN_TEST_DATA_DIR "/oxford/boat/img1.png");
  EXPECT_EQ(image.width(), 850);
  EXPECT_EQ(image.height(), 680);
  double sum = 0;
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) sum += image.at(x, y);
  const double mean = sum / (850.0 * 680.0);
  EXPECT_GT(mean, 30.0);
  EXPECT_LT(mean, 220.0);
  EXPECT_THROW(read_gray_image("/nonexistent/file.png"), Error);
}

}  // namespace
}  // namespace semtwin
