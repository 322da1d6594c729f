#include "array_conversions.hpp"

#include <sstream>

#include "core/error.hpp"

namespace py = pybind11;

namespace semtwin::python {

std::string describe_array(const py::array& a) {
  std::ostringstream s;
  s << py::str(a.dtype()).cast<std::string>() << " array of shape (";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

GrayImage to_gray(const py::array& image) {
  if (image.ndim() != 2) {
    throw InvalidInput("image must be a 2-D grey array (height x width) of uint8, uint16 or float32, not a " +
                       describe_array(image));
  }
  const int height = static_cast<int>(image.shape(0)), width = static_cast<int>(image.shape(1));
  if (width == 0 || height == 0) throw InvalidInput("image is empty: " + describe_array(image));
  if (image.dtype().is(py::dtype::of<std::uint8_t>())) {
    auto a = contiguous<std::uint8_t>(image);
    return GrayImage::from_uint8(a.data(), width, height);
  }
  if (image.dtype().is(py::dtype::of<std::uint16_t>())) {
    auto a = contiguous<std::uint16_t>(image);
    return GrayImage::from_uint16(a.data(), width, height);
  }
  if (image.dtype().is(py::dtype::of<float>())) {
    auto a = contiguous<float>(image);
    return GrayImage::from_float32(a.data(), width, height);
  }
  throw InvalidInput("image dtype must be uint8, uint16 or float32 (float32 in [0, 1]), not " + describe_array(image));
}

std::vector<std::uint8_t> to_mask(const py::array& mask, int width, int height) {
  if (mask.ndim() != 2 || mask.shape(0) != height || mask.shape(1) != width) {
    throw InvalidInput("mask must be a 2-D array of the image's shape (" + std::to_string(height) + ", " +
                       std::to_string(width) + "), not a " + describe_array(mask));
  }
  if (!mask.dtype().is(py::dtype::of<bool>()) && !mask.dtype().is(py::dtype::of<std::uint8_t>())) {
    throw InvalidInput("mask dtype must be bool or uint8, not " + describe_array(mask));
  }
  auto a = contiguous<std::uint8_t>(mask.dtype().is(py::dtype::of<bool>()) ? mask.attr("view")("uint8").cast<py::array>()
                                                                          : mask);
  return std::vector<std::uint8_t>(a.data(), a.data() + a.size());
}

}  // namespace semtwin::python
