// semtwin.IrRenderer: the twin's IR camera rendered natively (render/ir_renderer.hpp).
// Conversions only.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "joint_values.hpp"
#include "render/ir_renderer.hpp"

namespace py = pybind11;

namespace semtwin::python {

void bind_render(py::module_& m) {
  py::class_<render::IrRenderer>(m, "IrRenderer",
                                 "The twin's IR camera ray-cast natively (milliseconds, no Cycles): diffuse shading "
                                 "from the set-up's lights with shadows, Cycles' light units and pixel filter, sRGB.")
      .def(py::init([](const Setup& setup, int pixel_samples, int light_samples, int bounce_samples, double bounce_gain, bool bounce_rotation,
                       int threads) {
             render::IrRenderOptions o;
             o.pixel_samples = pixel_samples;
             o.light_samples = light_samples;
             o.threads = threads;
             o.bounce_samples = bounce_samples;
             o.bounce_gain = bounce_gain;
             o.bounce_rotation = bounce_rotation;
             return render::IrRenderer(setup, o);
           }),
           py::arg("setup"), py::arg("pixel_samples") = render::IrRenderOptions{}.pixel_samples,
           py::arg("light_samples") = render::IrRenderOptions{}.light_samples,
           py::arg("bounce_samples") = render::IrRenderOptions{}.bounce_samples,
           py::arg("bounce_gain") = render::IrRenderOptions{}.bounce_gain,
           py::arg("bounce_rotation") = render::IrRenderOptions{}.bounce_rotation, py::arg("threads") = 1)
      .def(
          "render",
          [](const render::IrRenderer& r, const JointValues& joints, const py::object& region) {
            const Configuration q = configuration(r.kinematics(), joints);
            render::IrRender out;
            {
              py::gil_scoped_release release;
              if (region.is_none()) {
                out = r.render_marker_box(q);
              } else {
                const auto b = region.cast<std::tuple<int, int, int, int>>();
                out = r.render(q, {std::get<0>(b), std::get<1>(b), std::get<2>(b), std::get<3>(b)});
              }
            }
            const int w = out.image.width(), h = out.image.height();
            py::array_t<float> image({h, w});
            py::array_t<bool> mask({h, w});
            auto iv = image.mutable_unchecked<2>();
            auto mv = mask.mutable_unchecked<2>();
            for (int y = 0; y < h; ++y)
              for (int x = 0; x < w; ++x) {
                iv(y, x) = out.image.at(x, y) / 255.0f;
                mv(y, x) = out.marker_mask[static_cast<std::size_t>(y) * w + x] != 0;
              }
            return py::make_tuple(image, mask, py::make_tuple(out.region.x0, out.region.y0, out.region.x1, out.region.y1));
          },
          py::arg("joints") = JointValues{}, py::arg("region") = py::none(),
          "(image float32 in [0, 1], sRGB-encoded, full frame; marker mask bool; region (x0, y0, x1, y1)) at joints "
          "(home for those not named). region None: the box around the marker, the rest black.")
      .def(
          "marker_box",
          [](const render::IrRenderer& r, const JointValues& joints, double margin_px) -> py::object {
            const auto b = r.marker_box(r.kinematics().validated(configuration(r.kinematics(), joints)), margin_px);
            if (!b) return py::none();
            return py::make_tuple(b->x0, b->y0, b->x1, b->y1);
          },
          py::arg("joints") = JointValues{}, py::arg("margin_px") = render::IrRenderOptions{}.marker_margin_px,
          "The marker's pixel box (x0, y0, x1, y1; exclusive ends) grown by margin_px, or None when it is not in "
          "front of the camera.");
}

}  // namespace semtwin::python
