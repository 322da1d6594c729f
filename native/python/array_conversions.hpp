// numpy arrays <-> the core's images, for every binding: refusals say what was given.
#pragma once

#include <pybind11/numpy.h>

#include <cstdint>
#include <string>
#include <vector>

#include "image/gray_image.hpp"

namespace semtwin::python {

// "uint8 array of shape (576, 604)"
std::string describe_array(const pybind11::array& a);

template <typename T>
pybind11::array_t<T, pybind11::array::c_style> contiguous(const pybind11::array& a) {
  return pybind11::array_t<T, pybind11::array::c_style>::ensure(a);
}

// uint8, uint16 or float32, two-dimensional; anything else is refused rather than guessed at.
GrayImage to_gray(const pybind11::array& image);

// bool or uint8 of the image's shape, nonzero where features may be.
std::vector<std::uint8_t> to_mask(const pybind11::array& mask, int width, int height);

}  // namespace semtwin::python
