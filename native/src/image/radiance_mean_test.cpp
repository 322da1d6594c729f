#include "image/radiance_mean.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"

namespace semtwin {
namespace {

// A radiance ramp with Gaussian noise in linear radiance, encoded: a noisy render of one view.
GrayImage noisy_render(const ToneResponse& response, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, sigma);
  GrayImage g(120, 40);
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x) g.at(x, y) = static_cast<float>(response.to_encoded(0.05 + 0.006 * x + n(rng)));
  return g;
}

TEST(RadianceMean, AveragesInLinearRadianceAndEncodesAgain) {
  const ToneResponse srgb = ToneResponse::srgb();
  RadianceMean mean(srgb);
  const GrayImage a = noisy_render(srgb, 0.0, 1);
  GrayImage b = a;
  for (int y = 0; y < b.height(); ++y)
    for (int x = 0; x < b.width(); ++x) b.at(x, y) = static_cast<float>(srgb.to_encoded(0.5 * srgb.to_linear(a.at(x, y))));
  mean.add(a);
  mean.add(b);
  ASSERT_EQ(mean.count(), 2);
  const GrayImage m = mean.encoded();
  for (int x = 0; x < a.width(); x += 7) {
    const double expected = srgb.to_encoded(0.75 * srgb.to_linear(a.at(x, 5)));
    EXPECT_NEAR(m.at(x, 5), expected, 1e-3) << x;
    // The mean of the encoded values is darker: sRGB is concave.
    EXPECT_LT(0.5 * (a.at(x, 5) + b.at(x, 5)), expected - 0.5) << x;
  }
}

TEST(RadianceMean, ItsNoiseFallsWithTheSquareRootOfTheCount) {
  const ToneResponse srgb = ToneResponse::srgb();
  const GrayImage clean = noisy_render(srgb, 0.0, 1);
  auto rms_linear_error = [&](const GrayImage& g) {
    double s = 0;
    for (int y = 0; y < g.height(); ++y)
      for (int x = 0; x < g.width(); ++x) s += std::pow(srgb.to_linear(g.at(x, y)) - srgb.to_linear(clean.at(x, y)), 2);
    return std::sqrt(s / (g.width() * g.height()));
  };
  RadianceMean mean(srgb);
  for (unsigned seed = 1; seed <= 9; ++seed) mean.add(noisy_render(srgb, 0.01, seed));
  EXPECT_NEAR(rms_linear_error(mean.encoded()), 0.01 / 3, 0.0004);
}

TEST(RadianceMean, RefusesEmptyOrMismatchedPictures) {
  RadianceMean mean(ToneResponse::srgb());
  EXPECT_THROW(mean.encoded(), InvalidInput);
  EXPECT_THROW(mean.add(GrayImage()), InvalidInput);
  mean.add(GrayImage(10, 10, 100.0f));
  EXPECT_THROW(mean.add(GrayImage(11, 10, 100.0f)), InvalidInput);
  EXPECT_EQ(mean.count(), 1);
  EXPECT_NEAR(mean.encoded().at(3, 3), 100.0f, 1e-3);
}

}  // namespace
}  // namespace semtwin
