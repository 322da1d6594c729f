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

void NoiseBands::factors(const std::vector<double>& level, const std::vector<double>& residual,
                         const std::vector<char>& used, const NoiseBandsOptions& options, std::vector<double>& factor) {
  const std::size_t n = level.size();
  factor.assign(n, 1.0);
  levels_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (used[i]) levels_.push_back(level[i]);
  const int bands = std::min({options.bands, 256, static_cast<int>(levels_.size()) / std::max(options.min_pixels_per_band, 1)});
  if (bands < 2) return;
  // Band edges at the brightness quantiles k / bands, each selected right of the last.
  edges_.resize(bands - 1);
  auto from = levels_.begin();
  for (int k = 1; k < bands; ++k) {
    const auto at = levels_.begin() + static_cast<std::ptrdiff_t>(levels_.size() * k / bands);
    std::nth_element(from, at, levels_.end());
    edges_[k - 1] = *at;
    from = at;
  }
  magnitudes_.resize(bands);
  for (auto& m : magnitudes_) m.clear();
  all_.clear();
  band_.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!used[i]) continue;
    band_[i] = static_cast<int>(std::upper_bound(edges_.begin(), edges_.end(), level[i]) - edges_.begin());
    magnitudes_[band_[i]].push_back(std::abs(residual[i]));
    all_.push_back(std::abs(residual[i]));
  }
  const double overall = robust_sigma(all_);
  if (!(overall > 0)) return;
  double band_factor[256];  // bands <= 256
  for (int b = 0; b < bands; ++b) {
    band_factor[b] = 1.0;
    const double sigma = robust_sigma(magnitudes_[b]);
    // Ties at an edge can leave a band nearly empty: it keeps the overall level.
    if (static_cast<int>(magnitudes_[b].size()) < options.min_pixels_per_band / 2 || !(sigma > 0)) continue;
    band_factor[b] = std::clamp(overall / sigma, 1.0 / options.max_factor, options.max_factor);
  }
  for (std::size_t i = 0; i < n; ++i)
    if (used[i]) factor[i] = band_factor[band_[i]];
}

void noise_band_factors(const std::vector<double>& level, const std::vector<double>& residual,
                        const std::vector<char>& used, const NoiseBandsOptions& options, std::vector<double>& factor) {
  NoiseBands bands;
  bands.factors(level, residual, used, options, factor);
}

}  // namespace semtwin::mapping
