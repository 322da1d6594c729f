// semtwin.detect_chessboard, calibrate_intrinsics, calibrate_hand_eye: images as paths or 2-D
// uint8/uint16 arrays, poses as 4x4 (mm), results as dicts of numpy arrays. Conversions only.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "array_conversions.hpp"
#include "bindings.hpp"
#include "calibration/hand_eye.hpp"
#include "calibration/intrinsics.hpp"
#include "calibration/lens_remap.hpp"
#include "calibration/response_fit.hpp"
#include "core/error.hpp"

namespace py = pybind11;

namespace semtwin::python {
namespace {

using namespace semtwin::calibration;

Board board_of(const std::pair<int, int>& columns_rows, double square_mm) {
  Board b{columns_rows.first, columns_rows.second, square_mm};
  b.check();
  return b;
}

// A path is read by the core; an array is taken as a grey frame, labelled by its place.
BoardView detect(const py::handle& item, const Board& board, const std::string& label, int window) {
  if (py::isinstance<py::str>(item)) {
    const std::string path = item.cast<std::string>();
    py::gil_scoped_release release;
    return detect_board_in_file(path, board, window);
  }
  const py::array a = py::array::ensure(item);
  if (!a || a.ndim() != 2)
    throw InvalidInput(label + ": expected an image path or a 2-D grey array" + (a ? ", got a " + describe_array(a) : ""));
  cv::Mat m;
  if (a.dtype().is(py::dtype::of<std::uint8_t>())) {
    auto c = contiguous<std::uint8_t>(a);
    m = cv::Mat(int(a.shape(0)), int(a.shape(1)), CV_8U, const_cast<std::uint8_t*>(c.data())).clone();
  } else if (a.dtype().is(py::dtype::of<std::uint16_t>())) {
    auto c = contiguous<std::uint16_t>(a);
    m = cv::Mat(int(a.shape(0)), int(a.shape(1)), CV_16U, const_cast<std::uint16_t*>(c.data())).clone();
  } else {
    throw InvalidInput(label + ": expected a uint8 or uint16 grey array, got a " + describe_array(a));
  }
  py::gil_scoped_release release;
  return detect_board(m, board, label, window);
}

std::vector<BoardView> detect_all(const py::list& images, const Board& board, int window) {
  std::vector<BoardView> views;
  for (std::size_t i = 0; i < images.size(); ++i)
    views.push_back(detect(images[i], board, "frame " + std::to_string(i), window));
  return views;
}

py::dict view_dict(const BoardView& v) {
  py::array_t<double> corners({static_cast<py::ssize_t>(v.corners_px.size()), py::ssize_t{2}});
  auto c = corners.mutable_unchecked<2>();
  for (std::size_t i = 0; i < v.corners_px.size(); ++i) c(i, 0) = v.corners_px[i].x, c(i, 1) = v.corners_px[i].y;
  py::dict d;
  d["source"] = v.source;
  d["found"] = v.found;
  d["corners"] = corners;
  d["image_size"] = py::make_tuple(v.image_size.width, v.image_size.height);
  return d;
}

template <std::size_t N>
py::array_t<double> array_of(const std::array<double, N>& a) {
  py::array_t<double> out(static_cast<py::ssize_t>(N));
  for (std::size_t i = 0; i < N; ++i) out.mutable_at(i) = a[i];
  return out;
}

// The fields every board calibration reports (Intrinsics and HandEye alike): the intrinsics'
// sigmas, the residuals, the views used and those without the board.
template <typename Calibration>
void put_fit(py::dict& d, const Calibration& c) {
  d["sigma_K"] = array_of(c.sigma_K);
  d["sigma_distortion"] = array_of(c.sigma_distortion);
  d["rms_px"] = c.rms_px;
  d["views_used"] = c.views_used;
  d["views_without_board"] = c.views_without_board;
  d["view_rms_px"] = c.view_rms_px;
}

py::list detections_of(const std::vector<BoardView>& views) {
  py::list detections;
  for (const auto& v : views) detections.append(view_dict(v));
  return detections;
}

py::dict sigma_dict(const PoseSigma& s) {
  py::dict d;
  d["translation_mm"] = Eigen::Vector3d(s.translation_mm);
  d["rotation_deg"] = Eigen::Vector3d(s.rotation_deg);
  return d;
}

// A 2-D numpy image as a cv::Mat sharing its memory (uint8, uint16 or float32), and back (copied).
cv::Mat mat_of(const py::array& a, const char* name) {
  if (a.ndim() != 2) throw InvalidInput(std::string(name) + ": expected a 2-D image, got a " + describe_array(a));
  int type = -1;
  if (a.dtype().is(py::dtype::of<std::uint8_t>())) type = CV_8U;
  else if (a.dtype().is(py::dtype::of<std::uint16_t>())) type = CV_16U;
  else if (a.dtype().is(py::dtype::of<float>())) type = CV_32F;
  else throw InvalidInput(std::string(name) + ": expected uint8, uint16 or float32, got a " + describe_array(a));
  if (!(a.flags() & py::array::c_style)) throw InvalidInput(std::string(name) + ": expected a C-contiguous array");
  return cv::Mat(int(a.shape(0)), int(a.shape(1)), type, const_cast<void*>(a.data()));
}

py::array array_of_mat(const cv::Mat& m) {
  const py::dtype dt = m.depth() == CV_8U ? py::dtype::of<std::uint8_t>()
                       : m.depth() == CV_16U ? py::dtype::of<std::uint16_t>() : py::dtype::of<float>();
  py::array out(dt, {m.rows, m.cols});
  for (int y = 0; y < m.rows; ++y) std::memcpy(static_cast<char*>(out.mutable_data()) + y * m.cols * m.elemSize(), m.ptr(y), m.cols * m.elemSize());
  return out;
}

geometry::Camera camera_of(const Eigen::Matrix3d& K, const std::vector<double>& distortion) {
  if (distortion.size() != 5 && !distortion.empty())
    throw InvalidInput("distortion: expected 5 values (k1 k2 p1 p2 k3), got " + std::to_string(distortion.size()));
  geometry::Distortion d;
  if (distortion.size() == 5) d = {distortion[0], distortion[1], distortion[2], distortion[3], distortion[4]};
  return geometry::Camera::from_matrix(K, d);
}

Resampling resampling_of(const std::string& s) {
  if (s == "linear") return Resampling::linear;
  if (s == "nearest") return Resampling::nearest;
  throw InvalidInput("resampling: expected 'linear' or 'nearest', got '" + s + "'");
}

}  // namespace

void bind_calibration(py::module_& m) {
  m.def(
      "detect_chessboard",
      [](py::object image, std::pair<int, int> board, double square_mm, std::string label, int corner_window) {
        return view_dict(detect(image, board_of(board, square_mm), label.empty() ? "frame" : label, corner_window));
      },
      py::arg("image"), py::arg("board") = std::make_pair(9, 6), py::arg("square_mm") = 25.0, py::arg("label") = "",
      py::arg("corner_window") = 0,
      "The chessboard's inner corners (board = (columns, rows)) in an image path or grey array: "
      "{source, found, corners (N x 2 px, OpenCV's order), image_size (w, h)}.");

  m.def(
      "calibrate_intrinsics",
      [](py::list images, std::pair<int, int> board_size, double square_mm, bool fix_aspect_ratio, int min_views,
         double min_view_spread_deg, int corner_window) {
        const Board board = board_of(board_size, square_mm);
        const std::vector<BoardView> views = detect_all(images, board, corner_window);
        IntrinsicsOptions o;
        o.fix_aspect_ratio = fix_aspect_ratio;
        o.min_views = min_views;
        o.min_view_spread_deg = min_view_spread_deg;
        Intrinsics c;
        {
          py::gil_scoped_release release;
          c = calibrate_intrinsics(views, board, o);
        }
        py::dict d;
        d["K"] = Eigen::Matrix3d(c.K);
        d["distortion"] = array_of(c.distortion);
        put_fit(d, c);
        d["image_size"] = py::make_tuple(c.image_size.width, c.image_size.height);
        py::list poses;
        for (const auto& p : c.camera_from_board) poses.append(Eigen::Matrix4d(p.matrix()));
        d["camera_from_board"] = poses;
        d["view_spread_deg"] = c.view_spread_deg;
        d["detections"] = detections_of(views);
        return d;
      },
      py::arg("images"), py::arg("board") = std::make_pair(9, 6), py::arg("square_mm") = 25.0,
      py::arg("fix_aspect_ratio") = false, py::arg("min_views") = 4, py::arg("min_view_spread_deg") = 10.0,
      py::arg("corner_window") = 0,
      "K, distortion (k1 k2 p1 p2 k3), their 1 sigma, the RMS reprojection error and the views used, from "
      "chessboard images (paths or grey arrays). ValueError for too few views, views all alike, no board found.");

  m.def(
      "calibrate_hand_eye",
      [](py::list images, const std::vector<Eigen::Matrix4d>& base_from_hand, const Eigen::Matrix3d& K,
         const std::vector<double>& distortion, std::pair<int, int> board_size, double square_mm,
         const std::string& mounting, int corner_window, bool refine_intrinsics) {
        const Board board = board_of(board_size, square_mm);
        if (base_from_hand.size() != images.size())
          throw InvalidInput("calibrate_hand_eye: " + std::to_string(images.size()) + " images but " +
                             std::to_string(base_from_hand.size()) + " carrier poses: one pose per image");
        if (mounting != "camera_fixed" && mounting != "camera_on_hand")
          throw InvalidInput("mounting: expected 'camera_fixed' or 'camera_on_hand', got '" + mounting + "'");
        const geometry::Camera camera = camera_of(K, distortion);
        const std::vector<BoardView> detected = detect_all(images, board, corner_window);
        std::vector<HandEyeView> views;
        for (std::size_t i = 0; i < detected.size(); ++i) {
          Eigen::Isometry3d p;
          p.matrix() = base_from_hand[i];
          views.push_back({detected[i], p});
        }
        HandEye h;
        {
          py::gil_scoped_release release;
          HandEyeOptions o;
          o.refine_intrinsics = refine_intrinsics;
          h = calibrate_hand_eye(views, board, camera,
                                 mounting == "camera_fixed" ? Mounting::camera_fixed : Mounting::camera_on_hand, o);
        }
        py::dict d;
        d["mounting"] = mounting;
        d["mount_from_camera"] = Eigen::Matrix4d(h.mount_from_camera.matrix());
        d["carrier_from_target"] = Eigen::Matrix4d(h.carrier_from_target.matrix());
        d["start_mount_from_camera"] = Eigen::Matrix4d(h.start_mount_from_camera.matrix());
        d["start_method"] = h.start_method;
        d["sigma_camera"] = sigma_dict(h.sigma_camera);
        d["sigma_target"] = sigma_dict(h.sigma_target);
        d["K"] = Eigen::Matrix3d(h.camera.matrix());
        const auto& hd = h.camera.distortion;
        d["distortion"] = std::vector<double>{hd.k1, hd.k2, hd.p1, hd.p2, hd.k3};
        d["refine_intrinsics"] = refine_intrinsics;
        put_fit(d, h);
        d["view_translation_mm"] = h.view_translation_mm;
        d["view_rotation_deg"] = h.view_rotation_deg;
        d["detections"] = detections_of(detected);
        return d;
      },
      py::arg("images"), py::arg("base_from_hand"), py::arg("K"), py::arg("distortion") = std::vector<double>{},
      py::arg("board") = std::make_pair(9, 6), py::arg("square_mm") = 25.0, py::arg("mounting") = "camera_fixed",
      py::arg("corner_window") = 0, py::arg("refine_intrinsics") = false,
      "The camera's pose from a chessboard seen at known carrier poses (4x4, mm): camera_fixed gives "
      "base_from_camera and hand_from_target, camera_on_hand hand_from_camera and base_from_target; with 1 sigma "
      "and the residuals.");

  m.def(
      "fit_response",
      [](py::list frames, const std::vector<double>& exposures, double dark_below, double saturated_above) {
        std::vector<cv::Mat> mats;
        std::vector<std::string> names;
        for (std::size_t i = 0; i < frames.size(); ++i) {
          if (py::isinstance<py::str>(frames[i])) {
            names.push_back(frames[i].cast<std::string>());
            mats.push_back(cv::imread(names.back(), cv::IMREAD_GRAYSCALE));
            if (mats.back().empty()) throw InvalidInput(names.back() + ": cannot be read as an image");
          } else {
            names.push_back("frame " + std::to_string(i));
            mats.push_back(mat_of(py::array::ensure(frames[i]), names.back().c_str()).clone());
          }
        }
        ResponseOptions o;
        o.dark_below = dark_below;
        o.saturated_above = saturated_above;
        ResponseFit f;
        {
          py::gil_scoped_release release;
          f = fit_response(mats, exposures, names, o);
        }
        py::dict d;
        d["gamma"] = f.gamma;
        d["sigma_gamma"] = f.sigma_gamma;
        d["black_level"] = f.black_level;
        d["rms_255"] = f.rms_255;
        d["pixels_used"] = f.pixels_used;
        d["samples_used"] = f.samples_used;
        d["sources"] = names;
        return d;
      },
      py::arg("frames"), py::arg("exposures"), py::arg("dark_below") = 10.0, py::arg("saturated_above") = 245.0,
      "The tone response value/255 = (exposure * radiance + black)^gamma from 8-bit frames (paths or arrays) "
      "of a still scene at known relative exposures: {gamma, sigma_gamma, black_level, rms_255, ...}.");

  m.def(
      "distort_image",
      [](py::array image, const Eigen::Matrix3d& K, const std::vector<double>& distortion, const std::string& resampling) {
        const cv::Mat in = mat_of(image, "image");
        const geometry::Camera camera = camera_of(K, distortion);
        cv::Mat out;
        {
          py::gil_scoped_release release;
          out = distort_image(in, camera, resampling_of(resampling));
        }
        return array_of_mat(out);
      },
      py::arg("image"), py::arg("K"), py::arg("distortion"), py::arg("resampling") = "linear",
      "A pinhole render as the distorting lens (K, k1 k2 p1 p2 k3) would show it; 'nearest' for labels.");

  m.def(
      "undistort_image",
      [](py::array image, const Eigen::Matrix3d& K, const std::vector<double>& distortion, const std::string& resampling) {
        const cv::Mat in = mat_of(image, "image");
        const geometry::Camera camera = camera_of(K, distortion);
        cv::Mat out;
        {
          py::gil_scoped_release release;
          out = undistort_image(in, camera, resampling_of(resampling));
        }
        return array_of_mat(out);
      },
      py::arg("image"), py::arg("K"), py::arg("distortion"), py::arg("resampling") = "linear",
      "A captured frame with the lens's distortion removed (the same K): an ideal pinhole image.");
}

}  // namespace semtwin::python
