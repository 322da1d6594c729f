#include "features/descriptor.hpp"

#include <array>
#include <cmath>

#include "features/orientation.hpp"

namespace semtwin {

namespace {

constexpr int kPoints = 20;  // Haar responses per side
constexpr double kPi = 3.14159265358979323846;

// Gaussian weights (sigma 3.3 s) of the 20 x 20 response points, made once.
const std::array<float, kPoints * kPoints>& weights() {
  static const std::array<float, kPoints * kPoints> table = [] {
    std::array<float, kPoints * kPoints> w{};
    const double sigma = 3.3;
    for (int b = 0; b < kPoints; ++b)
      for (int a = 0; a < kPoints; ++a) {
        const double u = a - 9.5, v = b - 9.5;
        w[b * kPoints + a] = static_cast<float>(std::exp(-(u * u + v * v) / (2 * sigma * sigma)));
      }
    return w;
  }();
  return table;
}

// ceil(t) = -floor(-t), floor by truncation corrected for negatives; branch-free.
inline int ceil_int(float t) {
  const int i = static_cast<int>(t);
  return i + (t > static_cast<float>(i));
}

// ceil() of each cell's box bounds along a row; branch-free so that it vectorises.
__attribute__((target_clones("avx2", "default"))) void cell_boxes(float x, float y, float ux, float uy, float width,
                                                                  int* x0, int* x1, int* y0, int* y1) {
  for (int a = 0; a < kDescriptorCells; ++a) {
    const float px = x + a * ux, py = y + a * uy;
    x0[a] = ceil_int(px);
    x1[a] = ceil_int(px + width);
    y0[a] = ceil_int(py);
    y1[a] = ceil_int(py + width);
  }
}

// The same boxes and their means in one pass, for a row whose boxes all lie inside the table: the
// four look-ups of each cell become vector gathers, and the loads of successive cells overlap
// instead of waiting on each other. `reciprocal[2 i + j]` is for a box base + i wide, base + j high.
__attribute__((target_clones("avx2", "default"))) void row_means_inside(const std::uint32_t* table, int stride,
                                                                        float x, float y, float ux, float uy,
                                                                        float width, int base,
                                                                        const float* reciprocal, float* out) {
  const float r00 = reciprocal[0], r01 = reciprocal[1], r10 = reciprocal[2], r11 = reciprocal[3];
  for (int a = 0; a < kDescriptorCells; ++a) {
    const float px = x + a * ux, py = y + a * uy;
    const int x0 = ceil_int(px), x1 = ceil_int(px + width), y0 = ceil_int(py), y1 = ceil_int(py + width);
    const int top = y0 * stride, bottom = y1 * stride;
    const std::uint32_t sum = table[bottom + x1] - table[bottom + x0] - table[top + x1] + table[top + x0];
    const bool wide = x1 - x0 > base, high = y1 - y0 > base;
    const float r = wide ? (high ? r11 : r10) : (high ? r01 : r00);
    out[a] = static_cast<float>(static_cast<std::int32_t>(sum)) * r;
  }
}

}  // namespace

void descriptor_cells(const IntegralImage& integral, const Feature& f, float* cells) {
  const double s = f.scale;
  const double angle = f.angle * kPi / 180.0;
  const double c = std::cos(angle), n = std::sin(angle);
  // Each cell is the box of pixels whose centres lie within s/2 of the cell centre (at least one).
  const double half = std::max(1.0, s) / 2.0;
  // The square's corners lie within 10 sqrt(2) s of the centre.
  const double reach = 10.0 * std::sqrt(2.0) * s + half + 2;
  const int m = integral.margin();  // within it the table holds the repeated edge
  const bool inside = f.x - reach >= -m && f.y - reach >= -m && f.x + reach < integral.width() + m &&
                      f.y + reach < integral.height() + m;
  const float unit = integral.unit();
  // A box spans floor(2 half) or one more pixels each way: four possible areas, their reciprocals.
  const int base = fast_floor(2 * half);
  float reciprocal[2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) reciprocal[i][j] = unit / static_cast<float>((base + i) * (base + j));
  const std::uint32_t* table = integral.row(0);
  const int stride = static_cast<int>(integral.stride());
  for (int b = 0; b < kDescriptorCells; ++b) {
    const double v = (b - 10) * s;
    // The row's 21 cells: cell a's centre is (x + a c s, y + a n s); its box spans the pixels with
    // centres within half of it.
    const float x = static_cast<float>(f.x - c * 10 * s - n * v - half);
    const float y = static_cast<float>(f.y - n * 10 * s + c * v - half);
    const float ux = static_cast<float>(c * s), uy = static_cast<float>(n * s), width = static_cast<float>(2 * half);
    float* out = cells + b * kDescriptorCells;
    if (inside) {
      row_means_inside(table, stride, x, y, ux, uy, width, base, &reciprocal[0][0], out);
      continue;
    }
    int x0[kDescriptorCells], x1[kDescriptorCells], y0[kDescriptorCells], y1[kDescriptorCells];
    cell_boxes(x, y, ux, uy, width, x0, x1, y0, y1);
    // Pass 2: four clamped look-ups per cell.
    for (int a = 0; a < kDescriptorCells; ++a) {
      const int wx = std::min(std::max(x1[a] - x0[a] - base, 0), 1), wy = std::min(std::max(y1[a] - y0[a] - base, 0), 1);
      out[a] = static_cast<float>(integral.box_clamped(x0[a], y0[a], x1[a], y1[a])) * reciprocal[wx][wy];
    }
  }
}

namespace {

// The 64-D sums: the band of five response rows of each sub-region row summed column by column
// (20 lanes wide, so it vectorises), then five columns at a time.
__attribute__((target_clones("avx2", "default"))) void sums64(const float* cells, const float* w, float* out) {
  for (int rb = 0; rb < 4; ++rb) {
    float sx[kPoints] = {}, sy[kPoints] = {}, ax[kPoints] = {}, ay[kPoints] = {};
    for (int b = 5 * rb; b < 5 * rb + 5; ++b) {
      const float* top = cells + b * kDescriptorCells;
      const float* bottom = top + kDescriptorCells;
      const float* weight = w + b * kPoints;
      for (int a = 0; a < kPoints; ++a) {
        const float dx = weight[a] * ((top[a + 1] + bottom[a + 1]) - (top[a] + bottom[a]));
        const float dy = weight[a] * ((bottom[a] + bottom[a + 1]) - (top[a] + top[a + 1]));
        sx[a] += dx;
        sy[a] += dy;
        ax[a] += std::abs(dx);
        ay[a] += std::abs(dy);
      }
    }
    for (int ra = 0; ra < 4; ++ra) {
      float* region = out + (rb * 4 + ra) * 4;
      float r0 = 0, r1 = 0, r2 = 0, r3 = 0;
      for (int a = 5 * ra; a < 5 * ra + 5; ++a) {
        r0 += sx[a];
        r1 += sy[a];
        r2 += ax[a];
        r3 += ay[a];
      }
      region[0] = r0;
      region[1] = r1;
      region[2] = r2;
      region[3] = r3;
    }
  }
}

// The 128-D sums, sub-region by sub-region so the eight sums stay in registers.
void sums128(const float* cells, const float* w, float* out) {
  for (int rb = 0; rb < 4; ++rb) {
    for (int ra = 0; ra < 4; ++ra) {
      float sum[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      for (int b = 5 * rb; b < 5 * rb + 5; ++b) {
        const float* top = cells + b * kDescriptorCells;
        const float* bottom = top + kDescriptorCells;
        for (int a = 5 * ra; a < 5 * ra + 5; ++a) {
          const float weight = w[b * kPoints + a];
          const float dx = weight * ((top[a + 1] + bottom[a + 1]) - (top[a] + bottom[a]));
          const float dy = weight * ((bottom[a] + bottom[a + 1]) - (top[a] + top[a + 1]));
          const int by_dy = dy < 0 ? 0 : 2, by_dx = dx < 0 ? 4 : 6;
          sum[by_dy] += dx;
          sum[by_dy + 1] += std::abs(dx);
          sum[by_dx] += dy;
          sum[by_dx + 1] += std::abs(dy);
        }
      }
      float* region = out + (rb * 4 + ra) * 8;
      for (int k = 0; k < 8; ++k) region[k] = sum[k];
    }
  }
}

}  // namespace

void describe(const IntegralImage& integral, const Feature& f, bool extended, float* out) {
  std::array<float, kDescriptorCells * kDescriptorCells> cells;
  descriptor_cells(integral, f, cells.data());
  const int length = extended ? 128 : 64;
  if (extended) {
    sums128(cells.data(), weights().data(), out);
  } else {
    sums64(cells.data(), weights().data(), out);
  }
  double norm = 0;
  for (int k = 0; k < length; ++k) norm += static_cast<double>(out[k]) * out[k];
  if (norm > 0) {
    const float inverse = static_cast<float>(1.0 / std::sqrt(norm));
    for (int k = 0; k < length; ++k) out[k] *= inverse;
  }
}

}  // namespace semtwin
