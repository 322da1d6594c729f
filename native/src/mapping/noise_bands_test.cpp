#include "mapping/noise_bands.hpp"

#include <gtest/gtest.h>

#include <random>

namespace semtwin::mapping {
namespace {

// Residuals whose spread grows with brightness, as shot noise and a render's Monte Carlo noise do.
void heteroscedastic(std::size_t n, std::vector<double>& level, std::vector<double>& residual, std::vector<char>& used) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> unit(0.0, 1.0);
  level.resize(n), residual.resize(n), used.assign(n, 1);
  for (std::size_t i = 0; i < n; ++i) {
    level[i] = uniform(rng);
    residual[i] = (0.002 + 0.02 * level[i]) * unit(rng);
  }
}

TEST(NoiseBands, WeighsEachPixelByTheSpreadAtItsBrightness) {
  std::vector<double> level, residual, factor;
  std::vector<char> used;
  heteroscedastic(6000, level, residual, used);
  used[0] = 0;
  noise_band_factors(level, residual, used, {}, factor);
  ASSERT_EQ(factor.size(), level.size());
  EXPECT_EQ(factor[0], 1.0);
  // Darkest and brightest sixth: sigma about 0.0037 and 0.0203, the overall robust sigma about 0.009.
  double dark = 0, bright = 0;
  int nd = 0, nb = 0;
  for (std::size_t i = 1; i < level.size(); ++i) {
    if (level[i] < 1.0 / 6) dark += factor[i], ++nd;
    if (level[i] > 5.0 / 6) bright += factor[i], ++nb;
  }
  dark /= nd, bright /= nb;
  EXPECT_GT(dark, 2.4);
  EXPECT_LT(dark, 3.0 + 1e-12);  // max_factor
  EXPECT_NEAR(bright, 0.47, 0.08);
  // Weighted, the residuals have one spread at every brightness.
  double low = 0, high = 0;
  for (std::size_t i = 1; i < level.size(); ++i) {
    const double r = residual[i] * factor[i];
    if (level[i] > 0.3 && level[i] < 0.45) low += r * r, ++nd;
    if (level[i] > 0.7 && level[i] < 0.85) high += r * r, ++nb;
  }
  EXPECT_NEAR(std::sqrt(low / high), 1.0, 0.25);
}

TEST(NoiseBands, LeavesEveryFactorAtOneWithOneBandOrTooFewPixels) {
  std::vector<double> level, residual, factor;
  std::vector<char> used;
  heteroscedastic(6000, level, residual, used);
  NoiseBandsOptions one;
  one.bands = 1;
  noise_band_factors(level, residual, used, one, factor);
  for (double f : factor) EXPECT_EQ(f, 1.0);
  heteroscedastic(60, level, residual, used);  // one band of 40 at most
  noise_band_factors(level, residual, used, {}, factor);
  for (double f : factor) EXPECT_EQ(f, 1.0);
  // A constant brightness: every pixel in one band, whatever the edges.
  heteroscedastic(600, level, residual, used);
  std::fill(level.begin(), level.end(), 0.5);
  noise_band_factors(level, residual, used, {}, factor);
  for (double f : factor) EXPECT_NEAR(f, 1.0, 1e-12);
}

}  // namespace
}  // namespace semtwin::mapping
