#include "features/orientation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace semtwin {

namespace {

constexpr int kRadius = 6;       // samples within 6 s
constexpr int kBins = 120;       // 3-degree bins: the window slides by 3 degrees
constexpr int kWindow = 20;      // 60 degrees
constexpr double kPi = 3.14159265358979323846;

struct Sample {
  int i, j;
  float weight;
};

// The grid points within the radius and their Gaussian (sigma 2 s) weights, made once.
const std::vector<Sample>& samples() {
  static const std::vector<Sample> table = [] {
    std::vector<Sample> s;
    for (int j = -kRadius; j <= kRadius; ++j)
      for (int i = -kRadius; i <= kRadius; ++i)
        if (i * i + j * j <= kRadius * kRadius)
          s.push_back({i, j, static_cast<float>(std::exp(-(i * i + j * j) / (2.0 * 2.0 * 2.0)))});
    return s;
  }();
  return table;
}

// atan2 to about 1e-5 rad, enough to pick a 3-degree bin, at a fraction of libm's cost. The
// quadrant corrections are arithmetic on 0/1 flags, not selects of computed values: GCC will not
// if-convert a floating-point operation that might trap, which kept the loop below scalar.
inline float fast_atan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float lo = ax < ay ? ax : ay, hi = ax < ay ? ay : ax;
  const float z = lo / (hi > 1e-30f ? hi : 1e-30f), z2 = z * z;
  float a = z * (0.99986600f + z2 * (-0.33029950f + z2 * (0.18014100f + z2 * (-0.08513300f + z2 * 0.02083510f))));
  const float steep = ay > ax ? 1.0f : 0.0f, left = x < 0 ? 1.0f : 0.0f, below = y < 0 ? 1.0f : 0.0f;
  a = steep * 1.57079633f + (1.0f - 2.0f * steep) * a;
  a = left * 3.14159265f + (1.0f - 2.0f * left) * a;
  return (1.0f - 2.0f * below) * a;
}

// The 3-degree bin of each response's direction, for all samples at once (vectorises).
__attribute__((target_clones("avx2", "default"))) void angle_bins(const float* gx, const float* gy, int n,
                                                                  int* bins) {
  const float to_bin = static_cast<float>(kBins / (2 * kPi));
  for (int k = 0; k < n; ++k) {
    const int bin = static_cast<int>((fast_atan2(gy[k], gx[k]) + static_cast<float>(kPi)) * to_bin);
    bins[k] = bin < 0 ? 0 : (bin > kBins - 1 ? kBins - 1 : bin);
  }
}

}  // namespace

double dominant_orientation(const IntegralImage& integral, double x, double y, double s) {
  // The wavelets of side 4 s centred on the sample grid (step s) tile a lattice of cells of side s
  // whose boundaries lie at x + k s, k = -8 .. 8 (and likewise in y): sample (a, b)'s x wavelet is
  // its right 2 x 4 cells minus its left 2 x 4, its y wavelet the lower minus the upper. So the
  // 17 x 17 table entries at the boundaries give every response, instead of twelve look-ups for each
  // of the 109 samples. A boundary at position t takes the pixels whose centres lie before it.
  // Cells are summed as means (pixel widths alternate between floor(s) and ceil(s)); beyond the
  // integral's margin a clamped look-up makes a box count zero, as elsewhere.
  constexpr int kEdges = 2 * (kRadius + 2) + 1;  // 17
  constexpr int kCells = kEdges - 1;              // 16
  const int m = integral.margin();
  int columns[kEdges], rows[kEdges];
  float column_width[kCells], row_height[kCells];
  for (int k = 0; k < kEdges; ++k) {
    columns[k] = fast_floor(x + (k - kRadius - 2) * s) + 1;
    rows[k] = fast_floor(y + (k - kRadius - 2) * s) + 1;
  }
  for (int k = 0; k < kCells; ++k) {
    column_width[k] = 1.0f / static_cast<float>(std::max(1, columns[k + 1] - columns[k]));
    row_height[k] = 1.0f / static_cast<float>(std::max(1, rows[k + 1] - rows[k]));
  }
  for (int k = 0; k < kEdges; ++k) {
    columns[k] = std::min(std::max(columns[k], -m), integral.width() + m);
    rows[k] = std::min(std::max(rows[k], -m), integral.height() + m);
  }
  std::uint32_t table[kEdges][kEdges];
  for (int j = 0; j < kEdges; ++j) {
    const std::uint32_t* row = integral.row(rows[j]);
    for (int i = 0; i < kEdges; ++i) table[j][i] = row[columns[i]];
  }
  float mean[kCells][kCells];
  for (int j = 0; j < kCells; ++j)
    for (int i = 0; i < kCells; ++i) {
      const std::int32_t sum =
          static_cast<std::int32_t>(table[j + 1][i + 1] - table[j + 1][i] - table[j][i + 1] + table[j][i]);
      mean[j][i] = static_cast<float>(sum) * (column_width[i] * row_height[j]);
    }
  // Four cells down (for x wavelets) and four across (for y wavelets).
  constexpr int kBands = kCells - 3;  // 13 = the samples per row and column
  float down[kBands][kCells], across[kCells][kBands];
  for (int j = 0; j < kBands; ++j)
    for (int i = 0; i < kCells; ++i) down[j][i] = (mean[j][i] + mean[j + 1][i]) + (mean[j + 2][i] + mean[j + 3][i]);
  for (int j = 0; j < kCells; ++j)
    for (int i = 0; i < kBands; ++i)
      across[j][i] = (mean[j][i] + mean[j][i + 1]) + (mean[j][i + 2] + mean[j][i + 3]);
  const std::vector<Sample>& grid = samples();
  const int n = static_cast<int>(grid.size());
  float gx[(2 * kRadius + 1) * (2 * kRadius + 1)], gy[(2 * kRadius + 1) * (2 * kRadius + 1)];
  for (int k = 0; k < n; ++k) {
    const Sample& p = grid[k];
    const int a = p.i + kRadius, b = p.j + kRadius;  // the sample's first cell, 0 .. 12
    const float dx = (down[b][a + 2] + down[b][a + 3]) - (down[b][a] + down[b][a + 1]);
    const float dy = (across[b + 2][a] + across[b + 3][a]) - (across[b][a] + across[b + 1][a]);
    gx[k] = dx * p.weight;
    gy[k] = dy * p.weight;
  }
  int bins[(2 * kRadius + 1) * (2 * kRadius + 1)];
  angle_bins(gx, gy, n, bins);
  std::array<float, kBins> sum_x{}, sum_y{};
  for (int k = 0; k < n; ++k) {
    sum_x[bins[k]] += gx[k];  // a zero response adds nothing wherever it lands
    sum_y[bins[k]] += gy[k];
  }
  // Running sums over the circular window.
  double wx = 0, wy = 0;
  for (int b = 0; b < kWindow; ++b) {
    wx += sum_x[b];
    wy += sum_y[b];
  }
  double best = -1, best_x = 0, best_y = 0;
  for (int b = 0; b < kBins; ++b) {
    const double length = wx * wx + wy * wy;
    if (length > best) {
      best = length;
      best_x = wx;
      best_y = wy;
    }
    wx += sum_x[(b + kWindow) % kBins] - sum_x[b];
    wy += sum_y[(b + kWindow) % kBins] - sum_y[b];
  }
  double degrees = std::atan2(best_y, best_x) * 180.0 / kPi;
  if (degrees < 0) degrees += 360.0;
  if (degrees >= 360.0) degrees -= 360.0;
  return degrees;
}

}  // namespace semtwin
