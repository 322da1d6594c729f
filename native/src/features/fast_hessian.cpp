#include "features/fast_hessian.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "core/parallel.hpp"

namespace semtwin {

namespace {

int floor_div(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
int ceil_div(int a, int b) { return -floor_div(-a, b); }

// Pixels [x0, x1] x [y0, y1] (inclusive: table entries, not boxes).
struct PixelWindow {
  int x0, y0, x1, y1;
};

// The integral image re-read with its columns split by phase modulo `step`, so that the entries a
// filter corner visits on successive cells of a row are contiguous and load as vectors. Only the
// entries of a window are copied: the filters of a region of interest reach a fraction of the
// image, and copying all of it for each octave cost more than filtering the region.
class PhaseTable {
 public:
  // `window` lies within the integral's table, margin included.
  PhaseTable(const IntegralImage& integral, int step, const PixelWindow& window) : integral_(integral), step_(step) {
    if (step == 1) return;  // the integral itself
    y0_ = window.y0;
    rows_ = window.y1 - window.y0 + 1;
    first_ = floor_div(window.x0, step);
    phase_cols_ = floor_div(window.x1, step) - first_ + 1;
    data_.assign(static_cast<std::size_t>(step) * rows_ * phase_cols_, 0u);
    for (int phase = 0; phase < step; ++phase) {
      // Columns (first_ + k) * step + phase inside the window.
      const int k0 = ceil_div(window.x0 - phase, step) - first_;
      const int k1 = floor_div(window.x1 - phase, step) - first_;
      for (int y = window.y0; y <= window.y1; ++y) {
        const std::uint32_t* column = integral.row(y) + (first_ + k0) * step + phase;
        std::uint32_t* out = data_.data() + (static_cast<std::size_t>(phase) * rows_ + y - y0_) * phase_cols_;
        for (int k = k0; k <= k1; ++k, column += step) out[k] = *column;
      }
    }
  }
  // Pointer p with p[i] = table(x + i * step, y), for cells i whose column lies in the window.
  const std::uint32_t* at(int y, int x) const {
    if (step_ == 1) return integral_.row(y) + x;
    const int phase = ((x % step_) + step_) % step_;
    return data_.data() + (static_cast<std::size_t>(phase) * rows_ + y - y0_) * phase_cols_ +
           (floor_div(x, step_) - first_);
  }

 private:
  const IntegralImage& integral_;
  int step_;
  int y0_ = 0;     // the window's first row
  int rows_ = 0;
  int first_ = 0;  // the lowest column index floor(x / step) stored
  int phase_cols_ = 0;
  std::vector<std::uint32_t> data_;
};

// Corner pointers of the filter's ten boxes for one row of cells, the first on pixel (x, y), in the
// order hessian_row reads. A box [x0, x1) x [y0, y1) takes four: T(x1,y1) - T(x0,y1) - T(x1,y0) +
// T(x0,y0). Corners lie from -r to r + 1 around the cell's pixel on either axis (r: half the size).
struct Corners {
  const std::uint32_t* p[40];
};

Corners corners(const PhaseTable& table, int filter_size, int x, int y) {
  const int l = filter_size / 3;  // lobe
  const int r = (filter_size - 1) / 2;
  const int m = (l - 1) / 2;
  Corners c;
  int k = 0;
  auto box = [&](int x0, int y0, int x1, int y1) {
    c.p[k++] = table.at(y + y1, x + x1);
    c.p[k++] = table.at(y + y1, x + x0);
    c.p[k++] = table.at(y + y0, x + x1);
    c.p[k++] = table.at(y + y0, x + x0);
  };
  box(-r, -l + 1, r + 1, l);       // Dxx: whole, weight 1
  box(-m, -l + 1, m + 1, l);       //      middle lobe, weight -3 (so -2 in all)
  box(-l + 1, -r, l, r + 1);       // Dyy: whole
  box(-l + 1, -m, l, m + 1);       //      middle lobe
  box(-l, -l, 0, 0);               // Dxy: top left, +1
  box(1, 1, l + 1, l + 1);         //      bottom right, +1
  box(1, -l, l + 1, 0);            //      top right, -1
  box(-l, 1, 0, l + 1);            //      bottom left, -1
  return c;
}

// One row of determinants. Unsigned arithmetic wraps like the table; each second derivative fits in
// an int32 by the choice of fraction bits. Compiled twice, and picked at run time, so that the same
// binary runs 8 lanes wide on AVX2 machines and still runs anywhere else.
__attribute__((target_clones("avx2", "default"))) void hessian_row(const Corners& c, int n, float norm,
                                                                   float* __restrict out) {
  const std::uint32_t* __restrict p[40];
  for (int k = 0; k < 40; ++k) p[k] = c.p[k];
  for (int i = 0; i < n; ++i) {
    auto box = [&](int k) { return p[k][i] - p[k + 1][i] - p[k + 2][i] + p[k + 3][i]; };
    const std::uint32_t xx = box(0) - 3u * box(4);
    const std::uint32_t yy = box(8) - 3u * box(12);
    const std::uint32_t xy = box(16) + box(20) - box(24) - box(28);
    const float dxx = static_cast<float>(static_cast<std::int32_t>(xx)) * norm;
    const float dyy = static_cast<float>(static_cast<std::int32_t>(yy)) * norm;
    const float dxy = static_cast<float>(static_cast<std::int32_t>(xy)) * norm;
    out[i] = dxx * dyy - 0.81f * dxy * dxy;
  }
}

// Cells [lo, hi) along one axis of `extent` pixels (cells 0 .. (extent - 1) / step) where a filter
// of half-size r fits inside the image and its margin of m pixels.
void valid_cells(int extent, int r, int step, int m, int& lo, int& hi) {
  lo = std::max(0, ceil_div(r - m, step));
  hi = std::min((extent - 1) / step + 1, floor_div(extent - 1 - r + m, step) + 1);
  if (hi < lo) hi = lo;
}

struct Window {
  int x0, y0, x1, y1;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  Window intersect(const Window& o) const {
    return {std::max(x0, o.x0), std::max(y0, o.y0), std::min(x1, o.x1), std::min(y1, o.y1)};
  }
  Window grown(int d) const { return {x0 - d, y0 - d, x1 + d, y1 + d}; }
};

// Three rows (j - 1, j, j + 1) of each of three adjacent layers (smaller, own, larger): rows[s][dy + 1].
using Neighbourhood = const float* [3][3];

// Quadratic fit through the 3x3x3 neighbourhood of a maximum at cell i; false when the fit has no
// well-defined peak within one sample.
bool interpolate(const Neighbourhood& rows, int i, Eigen::Vector3d& offset) {
  auto v = [&](int ds, int dy, int dx) { return static_cast<double>(rows[ds + 1][dy + 1][i + dx]); };
  const double c = v(0, 0, 0);
  Eigen::Vector3d g((v(0, 0, 1) - v(0, 0, -1)) / 2, (v(0, 1, 0) - v(0, -1, 0)) / 2, (v(1, 0, 0) - v(-1, 0, 0)) / 2);
  Eigen::Matrix3d h;
  h(0, 0) = v(0, 0, 1) - 2 * c + v(0, 0, -1);
  h(1, 1) = v(0, 1, 0) - 2 * c + v(0, -1, 0);
  h(2, 2) = v(1, 0, 0) - 2 * c + v(-1, 0, 0);
  h(0, 1) = h(1, 0) = (v(0, 1, 1) - v(0, 1, -1) - v(0, -1, 1) + v(0, -1, -1)) / 4;
  h(0, 2) = h(2, 0) = (v(1, 0, 1) - v(1, 0, -1) - v(-1, 0, 1) + v(-1, 0, -1)) / 4;
  h(1, 2) = h(2, 1) = (v(1, 1, 0) - v(1, -1, 0) - v(-1, 1, 0) + v(-1, -1, 0)) / 4;
  const double det = h.determinant();
  if (!(std::abs(det) > 1e-30)) return false;
  offset = -h.inverse() * g;
  return offset.cwiseAbs().maxCoeff() <= 1.0;
}

// 1 for the cells of row[i0, i1) above the threshold and both row neighbours, else 0, at
// flags[i - i0]. Compares only, so it vectorises; most cells fail.
__attribute__((target_clones("avx2", "default"))) void peak_flags(const float* row, int i0, int i1, float threshold,
                                                                  std::uint8_t* __restrict flags) {
  for (int i = i0; i < i1; ++i) {
    const float v = row[i];
    flags[i - i0] = static_cast<std::uint8_t>((v > threshold) & (v > row[i - 1]) & (v > row[i + 1]));
  }
}

// Those cells' indices, written to `out`; `flags` holds at least i1 - i0 + 8 bytes. The flags are
// read eight at a time, skipping the (usual) all-zero words, so the scan costs little more than the
// compares: on textured images a per-cell threshold test is a coin toss the predictor keeps losing.
int row_candidates(const float* row, int i0, int i1, float threshold, std::uint8_t* flags, int* out) {
  const int count = i1 - i0;
  if (count <= 0) return 0;
  peak_flags(row, i0, i1, threshold, flags);
  std::fill(flags + count, flags + count + 8, std::uint8_t{0});
  int n = 0;
  for (int k = 0; k < count; k += 8) {
    std::uint64_t word;
    std::memcpy(&word, flags + k, sizeof word);
    while (word != 0) {
      out[n++] = i0 + k + __builtin_ctzll(word) / 8;  // each flag byte is 0 or 1
      word &= word - 1;
    }
  }
  return n;
}

bool is_maximum(const Neighbourhood& rows, int i, float value) {
  // Its own layer first: most candidates fail there.
  for (int s : {1, 0, 2}) {
    for (int dy = 0; dy < 3; ++dy) {
      const float* row = rows[s][dy] + i;
      for (int dx = -1; dx <= 1; ++dx) {
        if ((s != 1 || dy != 1 || dx != 0) && !(value > row[dx])) return false;
      }
    }
  }
  return true;
}

}  // namespace

int detector_fraction_bits(const SurfOptions& options) {
  // Dxx's whole box and three times its middle lobe: (3l (2l-1) + 3 l (2l-1)) <= 4 L^2 / 3 pixels.
  const double largest = filter_size(options.octaves - 1, options.layers - 1);
  return IntegralImage::fraction_bits_for(4.0 / 3.0 * largest * largest);
}

int detector_margin(const SurfOptions& options) {
  // A feature's own filter L fits in the image; its scale neighbour one size up, L', must then fit
  // at the cell next to it, i.e. reach (L' - L) / 2 + step past the border.
  int margin = 0;
  for (int octave = 0; octave < options.octaves; ++octave) {
    const int step = options.initial_step << octave;
    for (int l = 1; l + 1 < options.layers; ++l) {
      margin = std::max(margin, (filter_size(octave, l + 1) - filter_size(octave, l)) / 2 + step);
    }
  }
  return std::min(margin, kMaxDetectorMargin);
}

namespace {

// The cells of one layer that get computed: those of `wanted` where the filter lies inside the image
// and its margin.
struct LayerPlan {
  int filter_size = 0;
  Window cells{0, 0, 0, 0};
  float norm = 0;  // fixed point to grey levels, divided by the filter area
};

LayerPlan plan_layer(const IntegralImage& integral, int filter_size, int step, const Window& wanted) {
  const int r = (filter_size - 1) / 2;
  int vx0, vx1, vy0, vy1;
  valid_cells(integral.width(), r, step, integral.margin(), vx0, vx1);
  valid_cells(integral.height(), r, step, integral.margin(), vy0, vy1);
  LayerPlan plan;
  plan.filter_size = filter_size;
  plan.cells.x0 = std::max(wanted.x0, vx0);
  plan.cells.x1 = std::max(plan.cells.x0, std::min(wanted.x1, vx1));
  plan.cells.y0 = std::max(wanted.y0, vy0);
  plan.cells.y1 = std::max(plan.cells.y0, std::min(wanted.y1, vy1));
  plan.norm = integral.unit() / static_cast<float>(filter_size * filter_size);
  return plan;
}

// The table entries the filters of these plans read at their cells (none: an empty window).
PixelWindow table_window(const std::vector<LayerPlan>& plans, int step) {
  PixelWindow w{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(), std::numeric_limits<int>::min(),
                std::numeric_limits<int>::min()};
  for (const LayerPlan& plan : plans) {
    if (plan.cells.empty()) continue;
    const int r = (plan.filter_size - 1) / 2;
    w.x0 = std::min(w.x0, plan.cells.x0 * step - r);
    w.x1 = std::max(w.x1, (plan.cells.x1 - 1) * step + r + 1);
    w.y0 = std::min(w.y0, plan.cells.y0 * step - r);
    w.y1 = std::max(w.y1, (plan.cells.y1 - 1) * step + r + 1);
  }
  if (w.x0 > w.x1) return {0, 0, -1, -1};
  return w;
}

// Row j of a layer's determinants into out[plan.cells.x0, plan.cells.x1) (cell units); zeros for a
// row outside the computed cells. Entries outside that column range are not touched.
void layer_row(const PhaseTable& table, const LayerPlan& plan, int step, int j, float* out) {
  const int n = plan.cells.x1 - plan.cells.x0;
  if (n <= 0) return;
  if (j < plan.cells.y0 || j >= plan.cells.y1) {
    std::fill(out + plan.cells.x0, out + plan.cells.x1, 0.0f);
    return;
  }
  const Corners c = corners(table, plan.filter_size, plan.cells.x0 * step, j * step);
  hessian_row(c, n, plan.norm, out + plan.cells.x0);
}

ResponseLayer response_layer(const IntegralImage& integral, const PhaseTable& table, int filter_size, int step,
                             int x0, int y0, int x1, int y1, int threads) {
  ResponseLayer layer;
  layer.filter_size = filter_size;
  layer.step = step;
  layer.cols = (integral.width() - 1) / step + 1;
  layer.rows = (integral.height() - 1) / step + 1;
  const LayerPlan plan = plan_layer(integral, filter_size, step, Window{x0, y0, x1, y1});
  layer.x0 = plan.cells.x0;
  layer.x1 = plan.cells.x1;
  layer.y0 = plan.cells.y0;
  layer.y1 = plan.cells.y1;
  layer.det.assign(static_cast<std::size_t>(layer.cols) * layer.rows, 0.0f);
  if (plan.cells.empty()) return layer;
  parallel_for(layer.y1 - layer.y0, threads, [&](int begin, int end) {
    for (int j = layer.y0 + begin; j < layer.y0 + end; ++j) {
      layer_row(table, plan, step, j, &layer.det[static_cast<std::size_t>(j) * layer.cols]);
    }
  });
  return layer;
}

}  // namespace

ResponseLayer compute_response_layer(const IntegralImage& integral, int filter_size, int step, int x0, int y0,
                                     int x1, int y1, int threads) {
  const LayerPlan plan = plan_layer(integral, filter_size, step, Window{x0, y0, x1, y1});
  const PhaseTable table(integral, step, table_window({plan}, step));
  return response_layer(integral, table, filter_size, step, x0, y0, x1, y1, threads);
}

BoxHessian box_hessian(const IntegralImage& integral, int filter_size, int x, int y) {
  const int l = filter_size / 3;
  const int r = (filter_size - 1) / 2;
  const int m = (l - 1) / 2;
  auto box = [&](int bx0, int by0, int bx1, int by1) {
    return static_cast<double>(integral.box_clamped(x + bx0, y + by0, x + bx1, y + by1));
  };
  const double norm = integral.unit() / static_cast<double>(filter_size * filter_size);
  BoxHessian h;
  h.dxx = static_cast<float>((box(-r, -l + 1, r + 1, l) - 3 * box(-m, -l + 1, m + 1, l)) * norm);
  h.dyy = static_cast<float>((box(-l + 1, -r, l, r + 1) - 3 * box(-l + 1, -m, l, m + 1)) * norm);
  h.dxy = static_cast<float>(
      (box(-l, -l, 0, 0) + box(1, 1, l + 1, l + 1) - box(1, -l, l + 1, 0) - box(-l, 1, 0, l + 1)) * norm);
  return h;
}

void check_options(const SurfOptions& o, int width, int height) {
  if (!(o.hessian_threshold >= 0.0) || !std::isfinite(o.hessian_threshold)) {
    throw InvalidInput("hessian_threshold must be a finite number >= 0");
  }
  if (o.octaves < 1 || o.octaves > 6) throw InvalidInput("octaves must lie in [1, 6], not " + std::to_string(o.octaves));
  if (o.layers < 3 || o.layers > 8) throw InvalidInput("layers must lie in [3, 8], not " + std::to_string(o.layers));
  if (o.initial_step < 1 || o.initial_step > 4) {
    throw InvalidInput("initial_step must lie in [1, 4], not " + std::to_string(o.initial_step));
  }
  if (o.threads < 0) throw InvalidInput("threads must be >= 0 (0: every core)");
  if (!o.roi.empty() && (o.roi.x < 0 || o.roi.y < 0 || o.roi.x + o.roi.width > width ||
                         o.roi.y + o.roi.height > height)) {
    throw InvalidInput("roi (x=" + std::to_string(o.roi.x) + ", y=" + std::to_string(o.roi.y) +
                       ", width=" + std::to_string(o.roi.width) + ", height=" + std::to_string(o.roi.height) +
                       ") does not lie inside the " + std::to_string(width) + "x" + std::to_string(height) +
                       " image");
  }
  if (o.roi.width < 0 || o.roi.height < 0) throw InvalidInput("roi width and height must not be negative");
}

std::vector<Feature> detect_fast_hessian(const IntegralImage& integral, const SurfOptions& options) {
  const int width = integral.width(), height = integral.height();
  check_options(options, width, height);
  const Region roi = options.roi.empty() ? Region{0, 0, width, height} : options.roi;
  std::vector<Feature> features;

  for (int octave = 0; octave < options.octaves; ++octave) {
    const int step = options.initial_step << octave;
    const int cols = (width - 1) / step + 1;
    // Cells whose pixel lies in the roi, plus one for the neighbours and one for interpolation
    // that lands a feature inside from a sample just outside.
    const Window roi_cells{floor_div(roi.x, step), floor_div(roi.y, step), ceil_div(roi.x + roi.width, step),
                           ceil_div(roi.y + roi.height, step)};
    const Window wanted = roi_cells.grown(2);
    std::vector<LayerPlan> plans;
    for (int l = 0; l < options.layers; ++l) plans.push_back(plan_layer(integral, filter_size(octave, l), step, wanted));
    // The cells searched in each inner layer.
    struct Search {
      int layer;
      Window cells;
    };
    std::vector<Search> searches;
    int first_row = std::numeric_limits<int>::max(), last_row = std::numeric_limits<int>::min();
    for (int l = 1; l + 1 < options.layers; ++l) {
      // Features whose own filter lies inside the image; only the scale neighbours one size up (and
      // the next cells) may reach into the margin's repeated edge. The largest filter fits least far
      // out; its computed cells bound every neighbour look-up.
      int ix0, ix1, iy0, iy1;
      valid_cells(width, (plans[l].filter_size - 1) / 2, step, 0, ix0, ix1);
      valid_cells(height, (plans[l].filter_size - 1) / 2, step, 0, iy0, iy1);
      const Window search =
          plans[l + 1].cells.grown(-1).intersect(Window{ix0, iy0, ix1, iy1}).intersect(roi_cells.grown(1));
      if (search.empty()) continue;
      searches.push_back({l, search});
      first_row = std::min(first_row, search.y0);
      last_row = std::max(last_row, search.y1);
    }
    if (searches.empty()) break;  // larger filters fit even less
    const PhaseTable table(integral, step, table_window(plans, step));
    const float threshold = static_cast<float>(options.hessian_threshold);
    // The determinants are made row by row, as the search needs them, into three rows per layer
    // (j - 1, j, j + 1) that stay in cache: whole layers would be megabytes, written, read once and
    // freed again per image (on this project's machines, page faults for fresh memory cost more
    // than the filtering). Bands of rows run independently, each recomputing its two edge rows.
    std::vector<std::vector<Feature>> found(last_row - first_row);  // by the band's first row
    parallel_for(last_row - first_row, options.threads, [&](int begin, int end) {
      const int layers = options.layers;
      std::vector<float> ring(static_cast<std::size_t>(layers) * 3 * cols, 0.0f);
      auto row_of = [&](int l, int j) { return ring.data() + (static_cast<std::size_t>(l) * 3 + (j + 3) % 3) * cols; };
      const int j0 = first_row + begin, j1 = first_row + end;
      for (int l = 0; l < layers; ++l) {
        layer_row(table, plans[l], step, j0 - 1, row_of(l, j0 - 1));
        layer_row(table, plans[l], step, j0, row_of(l, j0));
      }
      std::vector<int> candidates(cols);
      std::vector<std::uint8_t> flags(static_cast<std::size_t>(cols) + 8);
      std::vector<Feature>& out = found[begin];
      for (int j = j0; j < j1; ++j) {
        for (int l = 0; l < layers; ++l) layer_row(table, plans[l], step, j + 1, row_of(l, j + 1));
        for (const Search& s : searches) {
          if (j < s.cells.y0 || j >= s.cells.y1) continue;
          const int l = s.layer;
          Neighbourhood rows;
          for (int ds = 0; ds < 3; ++ds)
            for (int dy = 0; dy < 3; ++dy) rows[ds][dy] = row_of(l - 1 + ds, j - 1 + dy);
          const int size = plans[l].filter_size;
          const double size_step = plans[l + 1].filter_size - size;
          const float* row = rows[1][1];
          const int count = row_candidates(row, s.cells.x0, s.cells.x1, threshold, flags.data(), candidates.data());
          for (int c = 0; c < count; ++c) {
            const int i = candidates[c];
            const float value = row[i];
            if (!is_maximum(rows, i, value)) continue;
            Eigen::Vector3d offset;
            if (!interpolate(rows, i, offset)) continue;
            Feature f;
            f.x = (i + offset.x()) * step;
            f.y = (j + offset.y()) * step;
            if (f.x < roi.x - 0.5 || f.x >= roi.x + roi.width - 0.5 || f.y < roi.y - 0.5 ||
                f.y >= roi.y + roi.height - 0.5) {
              continue;  // its nearest pixel lies outside the roi
            }
            const int px = std::clamp(static_cast<int>(std::lround(f.x)), 0, width - 1);
            const int py = std::clamp(static_cast<int>(std::lround(f.y)), 0, height - 1);
            if (options.mask && options.mask[static_cast<std::size_t>(py) * width + px] == 0) continue;
            f.scale = 1.2 / 9.0 * (size + offset.z() * size_step);
            f.response = value;
            const BoxHessian h = box_hessian(integral, size, i * step, j * step);
            f.laplacian = h.dxx + h.dyy >= 0 ? 1 : -1;
            f.octave = octave;
            f.layer = l;
            out.push_back(f);
          }
        }
      }
    });
    for (const auto& band : found) features.insert(features.end(), band.begin(), band.end());
  }
  std::sort(features.begin(), features.end(), [](const Feature& a, const Feature& b) {
    if (a.response != b.response) return a.response > b.response;
    if (a.y != b.y) return a.y < b.y;
    if (a.x != b.x) return a.x < b.x;
    return a.scale < b.scale;
  });
  return features;
}

}  // namespace semtwin
