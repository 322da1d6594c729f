// The image tests' shared helpers (the features tests' too).
#pragma once

#include <random>

#include "image/gray_image.hpp"

namespace semtwin::test {

// Uniform random grey levels in [0, 255), the same for the same seed.
inline GrayImage random_image(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> grey(0.0f, 255.0f);
  GrayImage image(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) image.at(x, y) = grey(rng);
  return image;
}

}  // namespace semtwin::test
