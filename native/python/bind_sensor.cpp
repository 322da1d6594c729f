#include <pybind11/numpy.h>

#include <cstring>

#include "bindings.hpp"
#include "array_conversions.hpp"
#include "core/error.hpp"
#include "image/static_frame_average.hpp"
#include "sensor/ir_camera_model.hpp"
#include "setup/setup.hpp"

namespace py = pybind11;

namespace semtwin::python {

void bind_sensor(py::module_& m) {
  m.def(
      "simulate_ir_capture",
      [](py::array image, std::uint64_t seed, double blur_sigma_px, double vignetting, double gain,
         double black_level, double shot_noise, double read_noise, double line_jitter_px, double gamma,
         int bit_depth, double blur_along_lines_px, double fixed_pattern_gain, std::uint64_t pattern_seed,
         double interlace_offset_px, double knee, double knee_slope, int jpeg_quality) {
        if (image.ndim() != 2 || !py::isinstance<py::array_t<float>>(image))
          throw InvalidInput("simulate_ir_capture: expected a 2-D float32 array of linear radiance, got " +
                             std::to_string(image.ndim()) + "-D " + std::string(py::str(image.dtype())));
        auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(image);
        const cv::Mat linear(int(a.shape(0)), int(a.shape(1)), CV_32F, const_cast<float*>(a.data()));
        IrCameraModel model{blur_sigma_px, vignetting, gain, black_level, shot_noise, read_noise,
                            line_jitter_px, gamma, bit_depth, seed, blur_along_lines_px, fixed_pattern_gain,
                            pattern_seed, interlace_offset_px, knee, knee_slope, jpeg_quality};
        cv::Mat out;
        {
          py::gil_scoped_release release;
          out = simulate_ir_capture(linear, model);
        }
        if (bit_depth == 8) {
          py::array_t<std::uint8_t> result({out.rows, out.cols});
          std::memcpy(result.mutable_data(), out.data, out.total());
          return py::array(result);
        }
        py::array_t<std::uint16_t> result({out.rows, out.cols});
        std::memcpy(result.mutable_data(), out.data, out.total() * 2);
        return py::array(result);
      },
      py::arg("image"), py::arg("seed") = 1, py::arg("blur_sigma_px") = 0.7, py::arg("vignetting") = 0.25,
      py::arg("gain") = 1.0, py::arg("black_level") = 0.02, py::arg("shot_noise") = 0.004,
      py::arg("read_noise") = 0.008, py::arg("line_jitter_px") = 0.15, py::arg("gamma") = 1.0 / 2.2,
      py::arg("bit_depth") = 8, py::arg("blur_along_lines_px") = 0.0, py::arg("fixed_pattern_gain") = 0.0,
      py::arg("pattern_seed") = 7, py::arg("interlace_offset_px") = 0.0, py::arg("knee") = 1.0,
      py::arg("knee_slope") = 0.5, py::arg("jpeg_quality") = 0,
      "A render (2-D float32, linear radiance about 0..1) as an analogue IR chamber camera would capture "
      "it: blur (and more along the lines), vignetting, gain and fixed-pattern gain, shot and read noise, "
      "line jitter and interlacing, a knee, gamma, quantisation, JPEG. Deterministic per seed (the "
      "pattern per pattern_seed); returns uint8 or uint16. Defaults: sensor/ir_camera_model.hpp.");

  py::class_<StaticFrameAverage>(m, "StaticFrameAverage",
                                 "Temporal noise filter for a still scene: the running mean of the frames since "
                                 "the scene last changed (a share of pixels beyond change_sigmas of the noise "
                                 "restarts it), at most max_frames deep. Given a set-up, the frames are averaged "
                                 "in linear radiance through its camera's tone response and the mean encoded "
                                 "again (a mean of encoded values is biased where the response curves).")
      .def(py::init([](int max_frames, double change_sigmas, double changed_fraction, const Setup* setup) {
             StaticFrameAverageOptions options{max_frames, change_sigmas, changed_fraction, 0.5};
             if (setup != nullptr) options.response = setup->camera.response;
             return StaticFrameAverage(options);
           }),
           py::arg("max_frames") = 32, py::arg("change_sigmas") = 5.0, py::arg("changed_fraction") = 0.002,
           py::arg("setup") = nullptr)
      .def(
          "push",
          [](StaticFrameAverage& a, const py::array& frame) {
            const GrayImage gray = to_gray(frame);
            const GrayImage& mean = a.push(gray);
            // float32 on 0..1, as semtwin's image arguments take it (1.0 is an 8-bit 255).
            py::array_t<float> out({mean.height(), mean.width()});
            float* o = out.mutable_data();
            const float* in = mean.data();
            for (std::size_t i = 0, n = std::size_t(mean.width()) * mean.height(); i < n; ++i) o[i] = in[i] / 255.0f;
            return out;
          },
          py::arg("frame"), "Adds a frame (2-D uint8, uint16 or float32); returns the average, float32 on 0..1.")
      .def("reset", &StaticFrameAverage::reset)
      .def_property_readonly("count", &StaticFrameAverage::count, "Frames in the average.")
      .def_property_readonly("noise", &StaticFrameAverage::noise, "Estimated noise sigma of one frame (0-255).")
      .def_property_readonly("restarted", &StaticFrameAverage::restarted, "The last frame found the scene changed.");
}

}  // namespace semtwin::python
