// Summed-area table of a GrayImage in fixed point, for constant-time box sums.
//
// Pixels are stored as round(value * 2^fraction_bits) and summed in unsigned 32-bit arithmetic that
// wraps around. A box sum taken with four lookups is still exact as long as the true sum fits in
// 31 bits, whatever the image size, because the wrap cancels out. That keeps the table half the size
// of a double one and lets the detector run 8 lanes wide. Choose fraction_bits with
// fraction_bits_for(largest box area) so that no box the caller asks for can overflow.
//
// An optional margin extends the table `margin` pixels past every border with the nearest edge
// pixel repeated, so that filters may reach a little outside the image (the detector uses it to find
// features near the border; see features/fast_hessian.cpp). Coordinates stay those of the image.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>

#include "image/gray_image.hpp"

namespace semtwin {

class IntegralImage {
 public:
  IntegralImage() = default;
  // Throws InvalidInput for an empty image, fraction_bits outside [0, 8] or a negative margin.
  IntegralImage(const GrayImage& image, int fraction_bits, int margin = 0);

  // The most fraction bits (at most 8) with which a weighted sum of boxes whose absolute weights
  // times areas add up to `weighted_area` pixels of value 255 still fits in an int32.
  static int fraction_bits_for(double weighted_area);

  int width() const { return width_; }    // of the image; the table is (width+1) x (height+1)
  int height() const { return height_; }
  int fraction_bits() const { return fraction_bits_; }
  int margin() const { return margin_; }  // pixels of repeated edge beyond each border
  // 1 / 2^fraction_bits: multiplies a box sum back to grey levels.
  float unit() const { return unit_; }

  // Table entry: the sum of (margin-extended) pixels -margin <= x' < x, -margin <= y' < y, modulo
  // 2^32. Valid for -margin <= x <= width + margin, -margin <= y <= height + margin.
  std::uint32_t at(int x, int y) const { return row(y)[x]; }
  // Pointer to entry (0, y); entries to its left (down to -margin) and right are valid.
  const std::uint32_t* row(int y) const {
    return table_.get() + static_cast<std::ptrdiff_t>(y + margin_) * static_cast<std::ptrdiff_t>(stride_) + margin_;
  }
  std::size_t stride() const { return stride_; }

  // Sum over x0 <= x < x1, y0 <= y < y1 (in fixed point), for a box inside the image and margin.
  std::int32_t box(int x0, int y0, int x1, int y1) const {
    return static_cast<std::int32_t>(at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0));
  }
  // The same for any box: the parts outside the image and margin count as zero.
  std::int32_t box_clamped(int x0, int y0, int x1, int y1) const {
    x0 = std::clamp(x0, -margin_, width_ + margin_);
    x1 = std::clamp(x1, -margin_, width_ + margin_);
    y0 = std::clamp(y0, -margin_, height_ + margin_);
    y1 = std::clamp(y1, -margin_, height_ + margin_);
    return box(x0, y0, x1, y1);
  }

 private:
  int width_ = 0;
  int height_ = 0;
  int fraction_bits_ = 0;
  int margin_ = 0;
  float unit_ = 1.0f;
  std::size_t stride_ = 0;
  std::unique_ptr<std::uint32_t[]> table_;
};

}  // namespace semtwin
