// Summed-area table of a GrayImage in fixed point, for constant-time box sums.
//
// Pixels are stored as round(value * 2^fraction_bits) and summed in unsigned 32-bit arithmetic that
// wraps around. A box sum taken with four lookups is still exact as long as the true sum fits in
// 31 bits, whatever the image size, because the wrap cancels out. That keeps the table half the size
// of a double one and lets the detector run 8 lanes wide. Choose fraction_bits with
// fraction_bits_for(largest box area) so that no box the caller asks for can overflow.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "image/gray_image.hpp"

namespace semtwin {

class IntegralImage {
 public:
  IntegralImage() = default;
  // Throws InvalidInput for an empty image or fraction_bits outside [0, 8].
  IntegralImage(const GrayImage& image, int fraction_bits);

  // The most fraction bits (at most 8) with which a weighted sum of boxes whose absolute weights
  // times areas add up to `weighted_area` pixels of value 255 still fits in an int32.
  static int fraction_bits_for(double weighted_area);

  int width() const { return width_; }    // of the image; the table is (width+1) x (height+1)
  int height() const { return height_; }
  int fraction_bits() const { return fraction_bits_; }
  // 1 / 2^fraction_bits: multiplies a box sum back to grey levels.
  float unit() const { return unit_; }

  // Table entry: the sum of pixels x' < x, y' < y, modulo 2^32. Valid for 0 <= x <= width,
  // 0 <= y <= height.
  std::uint32_t at(int x, int y) const { return table_[static_cast<std::size_t>(y) * stride_ + x]; }
  const std::uint32_t* row(int y) const { return table_.data() + static_cast<std::size_t>(y) * stride_; }
  std::size_t stride() const { return stride_; }

  // Sum over x0 <= x < x1, y0 <= y < y1 (in fixed point), for a box inside the image.
  std::int32_t box(int x0, int y0, int x1, int y1) const {
    return static_cast<std::int32_t>(at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0));
  }
  // The same for any box: the parts outside the image count as zero.
  std::int32_t box_clamped(int x0, int y0, int x1, int y1) const {
    x0 = std::clamp(x0, 0, width_);
    x1 = std::clamp(x1, 0, width_);
    y0 = std::clamp(y0, 0, height_);
    y1 = std::clamp(y1, 0, height_);
    return box(x0, y0, x1, y1);
  }

 private:
  int width_ = 0;
  int height_ = 0;
  int fraction_bits_ = 0;
  float unit_ = 1.0f;
  std::size_t stride_ = 0;
  std::vector<std::uint32_t> table_;
};

}  // namespace semtwin
