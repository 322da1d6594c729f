#include "mapping/median_finder.hpp"

#include <algorithm>

namespace semtwin::mapping {

double MedianFinder::of(std::vector<double>& values) {
  const std::size_t n = values.size(), middle = n / 2;
  if (last_ > 0) {
    // +-25%: the band holds a few percent of the values, and the median stays inside it from
    // the second iteration on.
    const double lo = 0.8 * last_, hi = 1.25 * last_;
    band_.resize(n);
    std::size_t below = 0, inside = 0;
    for (const double v : values) {  // branch-free: each test is a coin toss for the predictor
      below += v < lo;
      band_[inside] = v;
      inside += (v >= lo) & (v <= hi);
    }
    if (below <= middle && middle < below + inside) {
      const auto at = band_.begin() + static_cast<std::ptrdiff_t>(middle - below);
      std::nth_element(band_.begin(), at, band_.begin() + static_cast<std::ptrdiff_t>(inside));
      return last_ = *at;
    }
  }
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle), values.end());
  return last_ = values[middle];
}

}  // namespace semtwin::mapping
