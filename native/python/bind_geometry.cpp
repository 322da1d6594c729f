// semtwin.find_homography, homography_dlt, estimate_pose, posit_coplanar, posit,
// pose_scaled_orthographic, refine_pose: numpy in (N x 2 pixels, N x 3 marker mm, 3 x 3 K,
// OpenCV-ordered distortion k1 k2 p1 p2 [k3]), numpy out. Conversions only.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>

#include "bindings.hpp"
#include "core/error.hpp"
#include "geometry/estimate_pose.hpp"
#include "geometry/homography.hpp"
#include "geometry/posit.hpp"
#include "geometry/refine_pose.hpp"
#include "geometry/robust_homography.hpp"

namespace py = pybind11;

namespace semtwin::python {

namespace {

using namespace semtwin::geometry;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// An N x D array (D = 2 or 3) as a D x N Eigen matrix.
template <int D>
Eigen::Matrix<double, D, Eigen::Dynamic> points(const Array& a, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != D)
    throw InvalidInput(std::string(name) + ": expected an N x " + std::to_string(D) + " array");
  Eigen::Matrix<double, D, Eigen::Dynamic> p(D, a.shape(0));
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (int d = 0; d < D; ++d) p(d, i) = r(i, d);
  return p;
}

Eigen::Matrix3d matrix3(const Array& a, const char* name) {
  if (a.ndim() != 2 || a.shape(0) != 3 || a.shape(1) != 3) throw InvalidInput(std::string(name) + ": expected a 3 x 3 array");
  Eigen::Matrix3d M;
  auto r = a.unchecked<2>();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) = r(i, j);
  return M;
}

Camera camera(const Array& K, const std::optional<Array>& dist) {
  Distortion d;
  if (dist) {
    const py::ssize_t n = dist->size();
    if (n != 4 && n != 5 && n != 0) throw InvalidInput("dist_coeffs: expected 4 or 5 values (k1 k2 p1 p2 [k3])");
    const double* v = dist->data();
    if (n >= 4) d.k1 = v[0], d.k2 = v[1], d.p1 = v[2], d.p2 = v[3];
    if (n == 5) d.k3 = v[4];
  }
  return Camera::from_matrix(matrix3(K, "K"), d);
}

Pose pose_from(const Array& R, const Array& t) {
  Pose p;
  p.R = matrix3(R, "R");
  if (t.size() != 3) throw InvalidInput("t: expected 3 values (mm)");
  for (int i = 0; i < 3; ++i) p.t(i) = t.data()[i];
  return p;
}

Loss loss_from(const std::string& s) {
  if (s == "squared") return Loss::squared;
  if (s == "huber") return Loss::huber;
  if (s == "cauchy") return Loss::cauchy;
  throw InvalidInput("loss: expected 'squared', 'huber' or 'cauchy', got '" + s + "'");
}

BranchChoice branch_from(const std::string& s) {
  if (s == "continuity") return BranchChoice::by_continuity;
  if (s == "error") return BranchChoice::by_error;
  throw InvalidInput("branch_rule: expected 'continuity' or 'error', got '" + s + "'");
}

Eigen::Matrix4d matrix4(const Pose& p) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = p.R;
  M.topRightCorner<3, 1>() = p.t;
  return M;
}

std::vector<PositBranch> branches(const PositResult& r) {
  std::vector<PositBranch> out;
  for (const PositBranch& b : r.branches)
    if (b.valid) out.push_back(b);
  return out;
}

}  // namespace

void bind_geometry(py::module_& m) {
  m.def(
      "homography_dlt",
      [](const Array& src, const Array& dst) { return homography_dlt(points<2>(src, "src"), points<2>(dst, "dst")); },
      py::arg("src"), py::arg("dst"),
      "Plain normalised DLT (SVD) through all N >= 4 correspondences: 3x3 H with dst ~ H src, "
      "H[2,2] = 1. ValueError for fewer than 4, NaN, repeated, collinear or degenerate points.");

  m.def("rotation_angle_deg", &rotation_angle_deg, py::arg("Ra"), py::arg("Rb"),
        "The angle (degrees) of the rotation between two 3x3 rotation matrices, Ra^T Rb.");

  m.def(
      "find_homography",
      [](const Array& src, const Array& dst, double threshold_px, double confidence, int max_iters,
         std::uint64_t seed) {
        RobustHomographyOptions o;
        o.threshold_px = threshold_px;
        o.confidence = confidence;
        o.max_iterations = max_iters;
        o.seed = seed;
        const RobustHomography r = find_homography(points<2>(src, "src"), points<2>(dst, "dst"), o);
        py::array_t<bool> mask(py::ssize_t(r.inliers.size()));
        auto w = mask.mutable_unchecked<1>();
        for (std::size_t i = 0; i < r.inliers.size(); ++i) w(py::ssize_t(i)) = r.inliers[i] != 0;
        py::object H = r.found ? py::cast(r.H) : py::none();
        return py::make_tuple(H, mask);
      },
      py::arg("src"), py::arg("dst"), py::arg("threshold_px") = 3.0, py::arg("confidence") = 0.999,
      py::arg("max_iters") = 2000, py::arg("seed") = std::uint64_t(0x5e3717),
      "LO-RANSAC (MSAC scoring, oriented sample checks, adaptive iterations) then least squares and "
      "Levenberg-Marquardt on the inliers. Returns (H, inlier mask); H is None when no homography "
      "has 4 or more inliers.");

  py::class_<PositBranch>(m, "PositBranch", "One POSIT branch: camera_from_marker (R, t in mm).")
      .def_property_readonly("R", [](const PositBranch& b) { return b.pose.R; })
      .def_property_readonly("t", [](const PositBranch& b) { return b.pose.t; })
      .def_property_readonly("camera_from_marker", [](const PositBranch& b) { return matrix4(b.pose); })
      .def_readonly("error_px", &PositBranch::error_px)
      .def_readonly("rms_px", &PositBranch::rms_px)
      .def_readonly("iterations", &PositBranch::iterations)
      .def_readonly("converged", &PositBranch::converged);

  m.def(
      "posit_coplanar",
      [](const Array& X, const Array& x, const Array& K, const std::optional<Array>& dist, int max_iters,
         double tolerance, const std::string& rule) {
        PositOptions o{max_iters, tolerance, branch_from(rule)};
        return branches(posit_coplanar(points<3>(X, "object_points"), points<2>(x, "image_points"), camera(K, dist), o));
      },
      py::arg("object_points"), py::arg("image_points"), py::arg("K"), py::arg("dist_coeffs") = std::nullopt,
      py::arg("max_iters") = 100, py::arg("tolerance") = 1e-10, py::arg("branch_rule") = "continuity",
      "Coplanar POSIT (Oberkampf, DeMenthon, Davis 1996): the valid branches, best first (1 or 2).");

  m.def(
      "posit",
      [](const Array& X, const Array& x, const Array& K, const std::optional<Array>& dist, int max_iters,
         double tolerance) {
        PositOptions o{max_iters, tolerance, BranchChoice::by_continuity};
        const PositResult r = posit(points<3>(X, "object_points"), points<2>(x, "image_points"), camera(K, dist), o);
        if (!r.branches[0].valid) throw semtwin::Error("posit: no pose puts every point in front of the camera");
        return r.branches[0];
      },
      py::arg("object_points"), py::arg("image_points"), py::arg("K"), py::arg("dist_coeffs") = std::nullopt,
      py::arg("max_iters") = 100, py::arg("tolerance") = 1e-10,
      "Classic POSIT (DeMenthon, Davis 1995) for object points spanning a volume.");

  m.def(
      "pose_scaled_orthographic",
      [](const Array& X, const Array& x, const Array& K, const std::optional<Array>& dist) {
        return branches(pose_scaled_orthographic(points<3>(X, "object_points"), points<2>(x, "image_points"), camera(K, dist)));
      },
      py::arg("object_points"), py::arg("image_points"), py::arg("K"), py::arg("dist_coeffs") = std::nullopt,
      "The scaled-orthographic pose (POSIT's first step, no iteration), for small distant markers.");

  py::class_<RefinedPose>(m, "RefinedPose", "A refined camera_from_marker with its uncertainty.")
      .def_property_readonly("R", [](const RefinedPose& r) { return r.pose.R; })
      .def_property_readonly("t", [](const RefinedPose& r) { return r.pose.t; })
      .def_property_readonly("camera_from_marker", [](const RefinedPose& r) { return matrix4(r.pose); })
      .def_readonly("rms_px", &RefinedPose::rms_px)
      .def_readonly("errors_px", &RefinedPose::errors_px)
      .def_readonly("covariance", &RefinedPose::covariance,
                    "6x6 over (rotation vector about the camera axes in degrees, t in mm)")
      .def_readonly("iterations", &RefinedPose::iterations)
      .def_readonly("converged", &RefinedPose::converged);

  m.def(
      "refine_pose",
      [](const Array& X, const Array& x, const Array& K, const Array& R, const Array& t,
         const std::optional<Array>& dist, const std::string& loss, double loss_scale_px, int max_iters) {
        RefineOptions o;
        o.loss = loss_from(loss);
        o.loss_scale_px = loss_scale_px;
        o.max_iterations = max_iters;
        return refine_pose(points<3>(X, "object_points"), points<2>(x, "image_points"), camera(K, dist), pose_from(R, t), o);
      },
      py::arg("object_points"), py::arg("image_points"), py::arg("K"), py::arg("R"), py::arg("t"),
      py::arg("dist_coeffs") = std::nullopt, py::arg("loss") = "squared", py::arg("loss_scale_px") = 1.0,
      py::arg("max_iters") = 50,
      "Levenberg-Marquardt on the reprojection error from (R, t); loss 'squared', 'huber' or 'cauchy'.");

  py::class_<PoseEstimate>(m, "PoseEstimate",
                           "estimate_pose's answer. R, t: camera_from_marker (t in mm); status 'ok' or what "
                           "went wrong; the pose is meaningful for 'ok' and 'poor_fit' only.")
      .def_property_readonly("status", [](const PoseEstimate& e) { return std::string(to_string(e.status)); })
      .def_property_readonly("ok", [](const PoseEstimate& e) { return e.status == PoseStatus::ok; })
      .def_readonly("message", &PoseEstimate::message)
      .def_property_readonly("R", [](const PoseEstimate& e) { return e.pose.R; })
      .def_property_readonly("t", [](const PoseEstimate& e) { return e.pose.t; })
      .def_property_readonly("camera_from_marker", [](const PoseEstimate& e) { return matrix4(e.pose); })
      .def_readonly("rms_px", &PoseEstimate::rms_px)
      .def_readonly("errors_px", &PoseEstimate::errors_px)
      .def_readonly("covariance", &PoseEstimate::covariance,
                    "6x6 over (rotation vector about the camera axes in degrees, t in mm)")
      .def_readonly("has_alternative", &PoseEstimate::has_alternative)
      .def_property_readonly("alternative_R",
                             [](const PoseEstimate& e) -> py::object {
                               return e.has_alternative ? py::cast(Eigen::Matrix3d(e.alternative.R)) : py::none();
                             })
      .def_property_readonly("alternative_t",
                             [](const PoseEstimate& e) -> py::object {
                               return e.has_alternative ? py::cast(Eigen::Vector3d(e.alternative.t)) : py::none();
                             })
      .def_readonly("alternative_rms_px", &PoseEstimate::alternative_rms_px)
      .def_readonly("ambiguous", &PoseEstimate::ambiguous)
      .def_readonly("coplanar", &PoseEstimate::coplanar)
      .def("__repr__", [](const PoseEstimate& e) {
        return "<PoseEstimate " + std::string(to_string(e.status)) + " rms " + std::to_string(e.rms_px) + " px>";
      });

  m.def(
      "estimate_pose",
      [](const Array& X, const Array& x, const Array& K, const std::optional<Array>& dist,
         const std::optional<Array>& previous_R, const std::optional<Array>& previous_t, bool refine,
         const std::string& loss, double loss_scale_px, double max_rms_px, double ambiguity_ratio) {
        EstimatePoseOptions o;
        o.refine = refine;
        o.refinement.loss = loss_from(loss);
        o.refinement.loss_scale_px = loss_scale_px;
        o.max_rms_px = max_rms_px;
        o.ambiguity_ratio = ambiguity_ratio;
        std::optional<Pose> previous;
        if (previous_R.has_value() != previous_t.has_value())
          throw InvalidInput("estimate_pose: give both previous_R and previous_t, or neither");
        if (previous_R) previous = pose_from(*previous_R, *previous_t);
        return estimate_pose(points<3>(X, "object_points"), points<2>(x, "image_points"), camera(K, dist), o, previous);
      },
      py::arg("object_points"), py::arg("image_points"), py::arg("K"), py::arg("dist_coeffs") = std::nullopt,
      py::arg("previous_R") = std::nullopt, py::arg("previous_t") = std::nullopt, py::arg("refine") = true,
      py::arg("loss") = "squared", py::arg("loss_scale_px") = 1.0, py::arg("max_rms_px") = 5.0,
      py::arg("ambiguity_ratio") = 1.5,
      "camera_from_marker from N marker points (N x 3 mm) and their images (N x 2 px): coplanar POSIT "
      "(both branches) or classic POSIT, then Levenberg-Marquardt. Degenerate data give a status, "
      "never an exception; malformed arguments raise ValueError.");
}

}  // namespace semtwin::python
