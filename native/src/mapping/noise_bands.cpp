#include "mapping/noise_bands.hpp"

#include <algorithm>
#include <cmath>

namespace semtwin::mapping {
namespace {

double robust_sigma(std::vector<double>& magnitudes) {
  if (magnitudes.empty()) return 0;
  const auto middle = magnitudes.begin() + magnitudes.size() / 2;
  std::nth_element(magnitudes.begin(), middle, magnitudes.end());
  return 1.4826 * *middle;
}

}  // namespace

void noise_band_factors(const std::vector<double>& level, const std::vector<double>& residual,
                        const std::vector<char>& used, const NoiseBandsOptions& options, std::vector<double>& factor) {
  const std::size_t n = level.size();
  factor.assign(n, 1.0);
  std::vector<double> levels;
  levels.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    if (used[i]) levels.push_back(level[i]);
  const int bands = std::min<int>(options.bands, static_cast<int>(levels.size()) / std::max(options.min_pixels_per_band, 1));
  if (bands < 2) return;
  // Band edges at the brightness quantiles k / bands.
  std::vector<double> edges(bands - 1);
  for (int k = 1; k < bands; ++k) {
    const auto at = levels.begin() + static_cast<std::ptrdiff_t>(levels.size() * k / bands);
    std::nth_element(levels.begin(), at, levels.end());
    edges[k - 1] = *at;
  }
  std::sort(edges.begin(), edges.end());
  auto band_of = [&](double v) { return static_cast<int>(std::upper_bound(edges.begin(), edges.end(), v) - edges.begin()); };
  std::vector<std::vector<double>> magnitudes(bands);
  std::vector<double> all;
  all.reserve(levels.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!used[i]) continue;
    magnitudes[band_of(level[i])].push_back(std::abs(residual[i]));
    all.push_back(std::abs(residual[i]));
  }
  const double overall = robust_sigma(all);
  if (!(overall > 0)) return;
  std::vector<double> band_factor(bands, 1.0);
  for (int b = 0; b < bands; ++b) {
    const double sigma = robust_sigma(magnitudes[b]);
    // Ties at an edge can leave a band nearly empty: it keeps the overall level.
    if (static_cast<int>(magnitudes[b].size()) < options.min_pixels_per_band / 2 || !(sigma > 0)) continue;
    band_factor[b] = std::clamp(overall / sigma, 1.0 / options.max_factor, options.max_factor);
  }
  for (std::size_t i = 0; i < n; ++i)
    if (used[i]) factor[i] = band_factor[band_of(level[i])];
}

}  // namespace semtwin::mapping
