#include "image/static_frame_average.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/error.hpp"

namespace semtwin {
namespace {

// A still scene: a bright square on a gradient, the square optionally shifted.
GrayImage scene(int shift, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, static_cast<float>(noise));
  GrayImage g(200, 150);
  for (int y = 0; y < 150; ++y)
    for (int x = 0; x < 200; ++x) {
      const bool square = x >= 60 + shift && x < 100 + shift && y >= 50 && y < 90;
      g.at(x, y) = (square ? 200.0f : 40.0f + 0.3f * x) + (noise > 0 ? n(rng) : 0.0f);
    }
  return g;
}

double rms_error(const GrayImage& a, const GrayImage& truth) {
  double s = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) s += std::pow(a.at(x, y) - truth.at(x, y), 2);
  return std::sqrt(s / (a.width() * a.height()));
}

TEST(StaticFrameAverage, CutsTheNoiseOfAStillSceneBySqrtN) {
  StaticFrameAverage average({16, 4.0, 0.002, 0.5});
  const GrayImage truth = scene(0, 0, 0);
  for (unsigned k = 0; k < 16; ++k) average.push(scene(0, 8.0, k + 1));
  EXPECT_EQ(average.count(), 16);
  EXPECT_NEAR(average.noise(), 8.0, 1.0);
  GrayImage last = average.push(scene(0, 8.0, 99));
  EXPECT_EQ(average.count(), 16);  // a moving window from here on
  EXPECT_LT(rms_error(last, truth), 8.0 / std::sqrt(16.0) * 1.3);
}

TEST(StaticFrameAverage, RestartsWhenTheSceneMoves) {
  StaticFrameAverage average;
  for (unsigned k = 0; k < 8; ++k) average.push(scene(0, 3.0, k + 1));
  ASSERT_EQ(average.count(), 8);
  const GrayImage& moved = average.push(scene(2, 3.0, 50));  // the square moves by 2 px
  EXPECT_TRUE(average.restarted());
  EXPECT_EQ(average.count(), 1);
  EXPECT_LT(rms_error(moved, scene(2, 0, 0)), 3.5);  // the new frame, not a smear of both
  average.push(scene(2, 3.0, 51));
  EXPECT_EQ(average.count(), 2);
  EXPECT_FALSE(average.restarted());
  average.push(GrayImage(100, 100, 5.0f));  // another size: a new scene
  EXPECT_EQ(average.count(), 1);
  EXPECT_THROW(average.push(GrayImage()), InvalidInput);
  EXPECT_THROW(StaticFrameAverage({0, 4.0, 0.002, 0.5}), InvalidInput);
}

// A camera that adds shot and read noise to linear radiance and then encodes with a gamma of
// 0.45 (as the IR camera model does): a dark and a mid-grey half.
GrayImage gamma_camera(unsigned seed, double dark, double grey) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  GrayImage g(120, 80);
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 120; ++x) {
      const double signal = x < 60 ? dark : grey;
      const double radiance = signal + std::sqrt(0.004 * signal + 0.008 * 0.008) * unit(rng);
      g.at(x, y) = static_cast<float>(255.0 * std::pow(std::clamp(radiance, 0.0, 1.0), 0.45));
    }
  return g;
}

double mean_of(const GrayImage& g, int x0, int x1) {
  double s = 0;
  for (int y = 0; y < g.height(); ++y)
    for (int x = x0; x < x1; ++x) s += g.at(x, y);
  return s / (g.height() * (x1 - x0));
}

TEST(StaticFrameAverage, AveragesInLinearRadianceGivenTheCamerasResponse) {
  const double dark = 0.05, grey = 0.5;
  StaticFrameAverage encoded({256, 5.0, 0.002, 0.5});
  StaticFrameAverageOptions options{256, 5.0, 0.002, 0.5};
  options.response = ToneResponse::power(0.45);
  StaticFrameAverage linear(options);
  const GrayImage* e = nullptr;
  const GrayImage* l = nullptr;
  for (unsigned k = 0; k < 256; ++k) {
    const GrayImage frame = gamma_camera(k + 1, dark, grey);
    e = &encoded.push(frame);
    l = &linear.push(frame);
  }
  ASSERT_EQ(linear.count(), 256);
  const double dark_truth = 255.0 * std::pow(dark, 0.45), grey_truth = 255.0 * std::pow(grey, 0.45);
  // The concave encoding turns zero-mean noise into darkening: 0.8 grey levels in the dark half.
  EXPECT_LT(mean_of(*e, 0, 60), dark_truth - 0.5);
  EXPECT_NEAR(mean_of(*l, 0, 60), dark_truth, 0.1);
  EXPECT_NEAR(mean_of(*l, 60, 120), grey_truth, 0.1);
  EXPECT_FALSE(linear.restarted());
}

}  // namespace
}  // namespace semtwin
