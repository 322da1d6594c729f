#include "image/integral_image.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace semtwin {

IntegralImage::IntegralImage(const GrayImage& image, int fraction_bits, int margin)
    : width_(image.width()), height_(image.height()), fraction_bits_(fraction_bits), margin_(margin) {
  if (image.empty()) throw InvalidInput("cannot build the integral image of an empty image");
  if (fraction_bits < 0 || fraction_bits > 8) {
    throw InvalidInput("integral image fraction bits must lie in [0, 8], not " + std::to_string(fraction_bits));
  }
  if (margin < 0) throw InvalidInput("integral image margin must not be negative, not " + std::to_string(margin));
  unit_ = 1.0f / static_cast<float>(1 << fraction_bits);
  const int padded_width = width_ + 2 * margin, padded_height = height_ + 2 * margin;
  stride_ = static_cast<std::size_t>(padded_width) + 1;
  // Not zero-filled first: every entry is written below (the first row and column are the zeros).
  table_.reset(new std::uint32_t[stride_ * (padded_height + 1)]);
  std::fill(table_.get(), table_.get() + stride_, 0u);
  const float scale = static_cast<float>(1 << fraction_bits);
  // Rows are summed kRows at a time: each row's running sum is a chain of dependent additions, and
  // side by side the chains of several rows overlap (one row alone waits on its chain).
  constexpr int kRows = 4;
  std::vector<std::uint32_t> values(static_cast<std::size_t>(kRows) * padded_width);
  for (int y = 0; y < padded_height; y += kRows) {
    const int rows = std::min(kRows, padded_height - y);
    for (int r = 0; r < rows; ++r) {
      // Row y + r of the padded image: the image row nearest to it, its ends repeated.
      const float* in = image.row(std::clamp(y + r - margin, 0, height_ - 1));
      std::uint32_t* v = values.data() + static_cast<std::size_t>(r) * padded_width;
      for (int x = 0; x < width_; ++x) {
        // >= 0: truncation rounds. Through int32, which converts in one instruction (uint32 does
        // not) and holds any value an in-range image gives.
        v[x + margin] = static_cast<std::uint32_t>(static_cast<std::int32_t>(in[x] * scale + 0.5f));
      }
      std::fill(v, v + margin, v[margin]);
      std::fill(v + margin + width_, v + padded_width, v[margin + width_ - 1]);
    }
    const std::uint32_t* above = table_.get() + static_cast<std::size_t>(y) * stride_;
    std::uint32_t* out = table_.get() + static_cast<std::size_t>(y + 1) * stride_;
    if (rows == kRows) {
      const std::uint32_t *v0 = values.data(), *v1 = v0 + padded_width, *v2 = v1 + padded_width,
                          *v3 = v2 + padded_width;
      std::uint32_t *o0 = out, *o1 = o0 + stride_, *o2 = o1 + stride_, *o3 = o2 + stride_;
      o0[0] = o1[0] = o2[0] = o3[0] = 0;
      std::uint32_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;  // the rows' prefix sums; they wrap harmlessly
      for (int x = 0; x < padded_width; ++x) {
        s0 += v0[x], s1 += v1[x], s2 += v2[x], s3 += v3[x];
        o0[x + 1] = above[x + 1] + s0;
        o1[x + 1] = o0[x + 1] + s1;
        o2[x + 1] = o1[x + 1] + s2;
        o3[x + 1] = o2[x + 1] + s3;
      }
      continue;
    }
    for (int r = 0; r < rows; ++r, above += stride_, out += stride_) {
      const std::uint32_t* v = values.data() + static_cast<std::size_t>(r) * padded_width;
      out[0] = 0;
      std::uint32_t running = 0;
      for (int x = 0; x < padded_width; ++x) {
        running += v[x];
        out[x + 1] = above[x + 1] + running;
      }
    }
  }
}

int IntegralImage::fraction_bits_for(double weighted_area) {
  const double limit = 2147483647.0 / (255.0 * std::max(1.0, weighted_area));
  int bits = 0;
  while (bits < 8 && std::ldexp(1.0, bits + 1) <= limit) ++bits;
  return bits;
}

}  // namespace semtwin
