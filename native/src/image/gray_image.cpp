#include "image/gray_image.hpp"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/error.hpp"

namespace semtwin {

namespace {

void check_size(int width, int height, int row_stride) {
  if (width <= 0 || height <= 0) {
    throw InvalidInput("image is empty (" + std::to_string(width) + "x" + std::to_string(height) + ")");
  }
  if (row_stride != 0 && row_stride < width) {
    throw InvalidInput("image row stride " + std::to_string(row_stride) + " is shorter than its width " +
                       std::to_string(width));
  }
}

template <typename T, typename Convert>
GrayImage convert(const T* pixels, int width, int height, int row_stride, Convert to_grey) {
  check_size(width, height, row_stride);
  const std::size_t stride = row_stride == 0 ? width : row_stride;
  GrayImage image(width, height);
  for (int y = 0; y < height; ++y) {
    const T* in = pixels + y * stride;
    float* out = image.row(y);
    for (int x = 0; x < width; ++x) out[x] = to_grey(in[x]);
  }
  return image;
}

}  // namespace

GrayImage::GrayImage(int width, int height, float value) : width_(width), height_(height) {
  if (width < 0 || height < 0) throw InvalidInput("image size must not be negative");
  pixels_.assign(static_cast<std::size_t>(width) * height, value);
}

GrayImage GrayImage::from_uint8(const std::uint8_t* pixels, int width, int height, int row_stride) {
  return convert(pixels, width, height, row_stride, [](std::uint8_t v) { return static_cast<float>(v); });
}

GrayImage GrayImage::from_uint16(const std::uint16_t* pixels, int width, int height, int row_stride) {
  return convert(pixels, width, height, row_stride,
                 [](std::uint16_t v) { return static_cast<float>(v) * (1.0f / 257.0f); });
}

GrayImage GrayImage::from_float32(const float* pixels, int width, int height, int row_stride) {
  check_size(width, height, row_stride);
  const std::size_t stride = row_stride == 0 ? width : row_stride;
  // Check first, so a bad pixel never reaches the fixed-point integral image.
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (!std::isfinite(pixels[y * stride + x])) {
        throw InvalidInput("image pixel (x=" + std::to_string(x) + ", y=" + std::to_string(y) +
                           ") is not finite (NaN or infinity)");
      }
    }
  }
  return convert(pixels, width, height, row_stride,
                 [](float v) { return 255.0f * std::min(1.0f, std::max(0.0f, v)); });
}

// The largest frame a file may hold: far above any chamber camera, well below what would exhaust
// memory when a corrupt header claims an absurd size.
constexpr long long kMaxImagePixels = 1LL << 25;  // 32 megapixels
// And the longest side: OpenImageIO decodes in blocks of up to 256 rows whatever the image's
// height, so a header claiming 10 million by 1 pixels had it allocate 11 GB (found by fuzz_image).
constexpr int kMaxImageSide = 16384;

GrayImage read_gray_image(const std::string& path) {
  auto input = OIIO::ImageInput::open(path);
  if (!input) throw Error("cannot read image '" + path + "': " + OIIO::geterror());
  const OIIO::ImageSpec& spec = input->spec();
  const std::string size = std::to_string(spec.width) + "x" + std::to_string(spec.height);
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    throw InvalidInput("image '" + path + "': empty (" + size + ", " + std::to_string(spec.nchannels) + " channels)");
  if (static_cast<long long>(spec.width) * spec.height > kMaxImagePixels)
    throw InvalidInput("image '" + path + "': " + size + " is larger than the " +
                       std::to_string(kMaxImagePixels >> 20) + " megapixels a frame may have");
  if (spec.width > kMaxImageSide || spec.height > kMaxImageSide)
    throw InvalidInput("image '" + path + "': " + size + " has a side longer than the " +
                       std::to_string(kMaxImageSide) + " pixels a frame may have");
  if (spec.depth > 1) throw InvalidInput("image '" + path + "': a volume image (depth " + std::to_string(spec.depth) + ")");
  // Grey needs the first channel, or the first three: ask for no more (OIIO scales integers to [0, 1]).
  const int channels = spec.nchannels >= 3 ? 3 : 1;
  // Left uninitialised: a corrupt header's size is then only paid for as far as the data decodes.
  const std::unique_ptr<float[]> pixels(new float[static_cast<std::size_t>(spec.width) * spec.height * channels]);
  if (!input->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, pixels.get())) {
    throw Error("cannot read pixels of '" + path + "': " + input->geterror());
  }
  GrayImage image(spec.width, spec.height);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const float* p = &pixels[(static_cast<std::size_t>(y) * spec.width + x) * channels];
      const float v = channels == 3 ? 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2] : p[0];
      // A float file's NaN or infinity is refused, as from_float32 refuses it.
      if (!std::isfinite(v))
        throw InvalidInput("image '" + path + "': pixel (x=" + std::to_string(x) + ", y=" + std::to_string(y) +
                           ") is not finite (NaN or infinity)");
      image.at(x, y) = 255.0f * std::min(1.0f, std::max(0.0f, v));
    }
  }
  return image;
}

}  // namespace semtwin
