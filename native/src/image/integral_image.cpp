#include "image/integral_image.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace semtwin {

IntegralImage::IntegralImage(const GrayImage& image, int fraction_bits)
    : width_(image.width()), height_(image.height()), fraction_bits_(fraction_bits) {
  if (image.empty()) throw InvalidInput("cannot build the integral image of an empty image");
  if (fraction_bits < 0 || fraction_bits > 8) {
    throw InvalidInput("integral image fraction bits must lie in [0, 8], not " + std::to_string(fraction_bits));
  }
  unit_ = 1.0f / static_cast<float>(1 << fraction_bits);
  stride_ = static_cast<std::size_t>(width_) + 1;
  table_.assign(stride_ * (height_ + 1), 0u);
  const float scale = static_cast<float>(1 << fraction_bits);
  for (int y = 0; y < height_; ++y) {
    const float* in = image.row(y);
    const std::uint32_t* above = row(y);
    std::uint32_t* out = table_.data() + (y + 1) * stride_;
    std::uint32_t running = 0;  // this row's prefix sum; wraps harmlessly
    for (int x = 0; x < width_; ++x) {
      running += static_cast<std::uint32_t>(in[x] * scale + 0.5f);  // >= 0: truncation rounds
      out[x + 1] = above[x + 1] + running;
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
