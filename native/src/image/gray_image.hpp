// A grey image in memory: row-major float intensities on the 0-255 scale of an 8-bit image, so
// that a Hessian threshold means the same thing whatever the source depth was.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace semtwin {

class GrayImage {
 public:
  GrayImage() = default;
  // A width x height image filled with `value`; throws InvalidInput for a negative size.
  GrayImage(int width, int height, float value = 0.0f);

  // Conversions from caller-owned pixels. `row_stride` counts elements (not bytes) between rows;
  // 0 means width. All throw InvalidInput for an empty or negative size.
  // uint8: taken as is.
  static GrayImage from_uint8(const std::uint8_t* pixels, int width, int height, int row_stride = 0);
  // uint16: 65535 maps to 255 (value / 257).
  static GrayImage from_uint16(const std::uint16_t* pixels, int width, int height, int row_stride = 0);
  // float32: 1.0 maps to 255; values outside [0, 1] are clamped (a render's highlights), NaN or
  // infinity throws InvalidInput naming the first bad pixel.
  static GrayImage from_float32(const float* pixels, int width, int height, int row_stride = 0);

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return width_ == 0 || height_ == 0; }
  float& at(int x, int y) { return pixels_[static_cast<std::size_t>(y) * width_ + x]; }
  float at(int x, int y) const { return pixels_[static_cast<std::size_t>(y) * width_ + x]; }
  const float* row(int y) const { return pixels_.data() + static_cast<std::size_t>(y) * width_; }
  float* row(int y) { return pixels_.data() + static_cast<std::size_t>(y) * width_; }
  const float* data() const { return pixels_.data(); }
  float* data() { return pixels_.data(); }

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<float> pixels_;
};

// Reads a file through OpenImageIO (any format it knows); colour is reduced to grey with Rec. 601
// luma weights, as OpenCV does. Throws Error when the file cannot be read, InvalidInput when it
// holds no usable frame (empty, over 32 megapixels, a volume, a NaN or infinite pixel).
GrayImage read_gray_image(const std::string& path);

}  // namespace semtwin
