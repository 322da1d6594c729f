// semtwin.surf / semtwin.match: numpy in, numpy out. Checks and conversions only; the work is in
// features/.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <optional>
#include <sstream>
#include <tuple>

#include "array_conversions.hpp"
#include "bindings.hpp"
#include "core/error.hpp"
#include "features/matcher.hpp"
#include "features/surf.hpp"

namespace py = pybind11;

namespace semtwin::python {

namespace {

std::string type_name(const py::handle& o) { return py::str(py::type::of(o).attr("__name__")).cast<std::string>(); }

py::array as_array(const py::object& o, const char* what) {
  if (!py::isinstance<py::array>(o)) {
    throw InvalidInput(std::string(what) + " must be a numpy array, not " + type_name(o));
  }
  return o.cast<py::array>();
}

// (x, y, width, height), four integers.
Region to_roi(const py::object& o) {
  Region r;
  bool ok = py::isinstance<py::sequence>(o) && !py::isinstance<py::str>(o) && py::len(o) == 4;
  if (ok) {
    int v[4];
    for (int i = 0; i < 4 && ok; ++i) {
      py::object item = o[py::int_(i)];
      ok = py::isinstance<py::int_>(item) || (py::hasattr(item, "__index__") && !py::isinstance<py::float_>(item));
      if (ok) v[i] = py::int_(item).cast<int>();
    }
    if (ok) r = {v[0], v[1], v[2], v[3]};
  }
  if (!ok) throw InvalidInput("roi must be four integers (x, y, width, height), not " + py::repr(o).cast<std::string>());
  if (r.empty()) throw InvalidInput("roi (x, y, width, height) must have a positive width and height");
  return r;
}


template <typename T, typename Get>
py::array_t<T> column(const SurfFeatures& f, Get get) {
  py::array_t<T> out(static_cast<py::ssize_t>(f.features.size()));
  auto m = out.template mutable_unchecked<1>();
  for (std::size_t i = 0; i < f.features.size(); ++i) m(i) = static_cast<T>(get(f.features[i]));
  return out;
}

Descriptors to_descriptors(const py::array& a) {
  if (a.ndim() != 2 || !a.dtype().is(py::dtype::of<float>())) {
    throw InvalidInput("descriptors must be a 2-D float32 array (N x 64 or N x 128), not a " + describe_array(a));
  }
  auto c = contiguous<float>(a);
  Descriptors d(a.shape(0), a.shape(1));
  std::copy(c.data(), c.data() + c.size(), d.data());
  return d;
}

py::tuple match_result(const std::vector<Match>& matches) {
  py::array_t<std::int64_t> pairs({static_cast<py::ssize_t>(matches.size()), static_cast<py::ssize_t>(2)});
  py::array_t<float> distances(static_cast<py::ssize_t>(matches.size()));
  auto p = pairs.mutable_unchecked<2>();
  auto d = distances.mutable_unchecked<1>();
  for (std::size_t i = 0; i < matches.size(); ++i) {
    p(i, 0) = matches[i].query;
    p(i, 1) = matches[i].train;
    d(i) = matches[i].distance;
  }
  return py::make_tuple(pairs, distances);
}

MatchOptions match_options(double ratio, bool mutual, int threads) {
  MatchOptions o;
  o.ratio = ratio;
  o.mutual = mutual;
  o.threads = threads;
  return o;
}

}  // namespace

void bind_features(py::module_& m) {
  py::class_<SurfFeatures>(m, "SurfFeatures",
                           "SURF features of one image, row i of every array describing feature i, by decreasing "
                           "response. Pixel coordinates follow OpenCV (pixel centres at integers).")
      .def_property_readonly("xy",
                             [](const SurfFeatures& f) {
                               py::array_t<double> out({static_cast<py::ssize_t>(f.features.size()),
                                                        static_cast<py::ssize_t>(2)});
                               auto a = out.mutable_unchecked<2>();
                               for (std::size_t i = 0; i < f.features.size(); ++i) {
                                 a(i, 0) = f.features[i].x;
                                 a(i, 1) = f.features[i].y;
                               }
                               return out;
                             },
                             "N x 2 float64: x, y in pixels")
      .def_property_readonly("scale", [](const SurfFeatures& f) { return column<double>(f, [](const Feature& x) { return x.scale; }); },
                             "sigma of the filter: 1.2 for 9x9, 1.2 L / 9 for L x L (OpenCV's keypoint size is 7.5 sigma)")
      .def_property_readonly("angle", [](const SurfFeatures& f) { return column<double>(f, [](const Feature& x) { return x.angle; }); },
                             "orientation in degrees [0, 360), from +x towards +y (as cv::KeyPoint.angle)")
      .def_property_readonly("response", [](const SurfFeatures& f) { return column<float>(f, [](const Feature& x) { return x.response; }); },
                             "Hessian determinant (area-normalised box filters, 0-255 grey scale)")
      .def_property_readonly("laplacian", [](const SurfFeatures& f) { return column<std::int8_t>(f, [](const Feature& x) { return x.laplacian; }); },
                             "sign of the Hessian's trace: +1 dark blob, -1 bright blob")
      .def_property_readonly("octave", [](const SurfFeatures& f) { return column<std::int32_t>(f, [](const Feature& x) { return x.octave; }); })
      .def_property_readonly("descriptors",
                             [](const SurfFeatures& f) {
                               py::array_t<float> out({static_cast<py::ssize_t>(f.descriptors.rows()),
                                                       static_cast<py::ssize_t>(f.descriptors.cols())});
                               std::copy(f.descriptors.data(), f.descriptors.data() + f.descriptors.size(),
                                         out.mutable_data());
                               return out;
                             },
                             "N x 64 (or N x 128, extended) float32, unit length")
      .def("__len__", [](const SurfFeatures& f) { return f.features.size(); })
      .def("__repr__", [](const SurfFeatures& f) {
        return "<semtwin.SurfFeatures: " + std::to_string(f.features.size()) + " features, " +
               std::to_string(f.descriptors.cols()) + "-D descriptors>";
      });

  m.def(
      "surf",
      [](const py::object& image, double hessian_threshold, int octaves, int layers, bool upright, bool extended,
         const py::object& mask, const py::object& roi, int initial_step, int threads) {
        const GrayImage gray = to_gray(as_array(image, "image"));
        SurfOptions o;
        o.hessian_threshold = hessian_threshold;
        o.octaves = octaves;
        o.layers = layers;
        o.upright = upright;
        o.extended = extended;
        o.initial_step = initial_step;
        o.threads = threads;
        if (!roi.is_none()) o.roi = to_roi(roi);
        std::vector<std::uint8_t> mask_bytes;
        if (!mask.is_none()) {
          mask_bytes = to_mask(as_array(mask, "mask"), gray.width(), gray.height());
          o.mask = mask_bytes.data();
        }
        py::gil_scoped_release release;
        return detect_and_describe(gray, o);
      },
      py::arg("image"), py::arg("hessian_threshold") = SurfOptions{}.hessian_threshold,
      py::arg("octaves") = SurfOptions{}.octaves, py::arg("layers") = SurfOptions{}.layers, py::arg("upright") = false,
      py::arg("extended") = false, py::arg("mask") = py::none(),
      py::arg("roi") = py::none(), py::arg("initial_step") = 1, py::arg("threads") = 1,
      "SURF (Bay et al. 2008) on a 2-D uint8, uint16 or float32 ([0, 1]) grey image.\n\n"
      "hessian_threshold is on Bay's scale (box responses normalised by filter area, 0-255 grey levels); "
      "16 is about OpenCV SURF's 400 (it normalises each lobe by its own area); the default 28 goes with the "
      "default 6 layers (4 scales searched per octave; Bay's layout is layers=4 with 16). mask: bool/uint8 array of the image's shape, features "
      "kept where nonzero. roi: (x, y, width, height) in pixels, only features inside it are sought (and only "
      "there is work done). threads: 1 (default, deterministic) or more / 0 for every core; results are the same.\n"
      "Raises ValueError for anything else, empty or NaN images, images under 9x9.");

  m.def(
      "match",
      [](const SurfFeatures& a, const SurfFeatures& b, double ratio, bool mutual, int threads) {
        const MatchOptions o = match_options(ratio, mutual, threads);
        std::vector<Match> matches;
        {
          py::gil_scoped_release release;
          matches = match_descriptors(a, b, o);
        }
        return match_result(matches);
      },
      py::arg("a"), py::arg("b"), py::arg("ratio") = 0.8, py::arg("mutual") = true, py::arg("threads") = 1,
      "Matches two SurfFeatures by SSD of their descriptors, only between equal Laplacian signs, with the "
      "nearest / second-nearest ratio test (on Euclidean distance) and optionally a mutual check. Returns "
      "(pairs, distances): pairs an M x 2 int64 array of (index in a, index in b), distances the M SSDs.");
  m.def(
      "match",
      [](const py::array& a, const py::array& b, double ratio, bool mutual, int threads) {
        const Descriptors da = to_descriptors(a), db = to_descriptors(b);
        const MatchOptions o = match_options(ratio, mutual, threads);
        std::vector<Match> matches;
        {
          py::gil_scoped_release release;
          matches = match_descriptors(da, db, {}, {}, o);
        }
        return match_result(matches);
      },
      py::arg("a"), py::arg("b"), py::arg("ratio") = 0.8, py::arg("mutual") = true, py::arg("threads") = 1,
      "The same for two plain float32 descriptor arrays (no Laplacian signs: all pairs compared).");
}

}  // namespace semtwin::python
