// semtwin.build_reference_map / semtwin.FrameMapper: the mapping's frame-processing core in Python.
// Conversions only; the work is in mapping/.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>

#include "array_conversions.hpp"
#include "bindings.hpp"
#include "frame_result_dict.hpp"
#include "joint_values.hpp"
#include "core/error.hpp"
#include "mapping/frame_mapper.hpp"
#include "mapping/render_loop.hpp"

namespace py = pybind11;

namespace semtwin::python {

namespace {

using Values = JointValues;

Eigen::Matrix4d matrix(const geometry::Pose& p) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = p.R;
  m.topRightCorner<3, 1>() = p.t;
  return m;
}

template <typename M>
Eigen::MatrixXd rows_of(const M& columns) {
  return columns.transpose();
}

std::vector<std::uint8_t> optional_mask(const py::object& mask, int width, int height) {
  if (mask.is_none()) return {};
  return to_mask(mask.cast<py::array>(), width, height);
}

// A FrameMapper owns its set-up, so that Python may drop the Setup it was made from.
struct PyMapper {
  Setup setup;
  std::unique_ptr<mapping::FrameMapper> mapper;
};

mapping::ReferenceMap reference_from(const Setup& setup, const KinematicTree& tree, const py::array& image,
                                     const py::object& mask, const Values& joints, double hessian_threshold) {
  const GrayImage gray = to_gray(image);
  const Configuration q = tree.validated(configuration(tree, joints));
  const Eigen::Isometry3d t = tree.camera_from_frame("marker", q);
  mapping::ReferenceMapOptions options;
  options.surf.hessian_threshold = hessian_threshold;
  const auto& d = setup.camera.distortion;
  const geometry::Camera camera =
      geometry::Camera::from_matrix(setup.camera.K(), geometry::Distortion{d[0], d[1], d[2], d[3], d[4]});
  return mapping::build_reference_map(gray, optional_mask(mask, gray.width(), gray.height()),
                                      mapping::MarkerModel::from_setup(setup), camera, {t.linear(), t.translation()},
                                      options);
}

}  // namespace

py::dict result_dict(const KinematicTree& tree, const mapping::FrameResult& r) {
  py::dict d;
  d["status"] = mapping::to_string(r.status);
  d["message"] = r.message;
  d["joints"] = named(tree, r.joints);
  // before the snap to the steps (a frame refused before the mapper ran has only the last good joints)
  d["measured_joints"] = named(tree, r.measured_joints.size() == r.joints.size() ? r.measured_joints : r.joints);
  d["camera_from_marker"] = matrix(r.camera_from_marker);
  d["camera_from_marker_kinematic"] = matrix(r.camera_from_marker_kinematic);
  d["covariance"] = r.covariance;
  d["pose_rms_px"] = r.pose_rms_px;
  d["photometric_rms"] = r.photometric_rms;
  d["reprojection_px"] = r.reprojection_px;
  d["ik_error_mm"] = r.ik_error_mm;
  d["ik_error_deg"] = r.ik_error_deg;
  d["features"] = r.features;
  d["matches"] = r.matches;
  d["inliers"] = r.inliers;
  d["corners"] = r.corners;
  d["surface_pixels"] = r.surface_pixels;
  d["photometric_message"] = r.photometric_message;
  d["frame_blur_px"] = r.frame_blur_px;
  d["frame_blur_anisotropy_px2"] = r.frame_blur_anisotropy_px2;
  d["frame_response_exponent"] = r.frame_response_exponent;
  d["roi"] = py::make_tuple(r.roi.x, r.roi.y, r.roi.width, r.roi.height);
  d["frame_px"] = rows_of(r.frame_px);
  d["marker_xyz"] = rows_of(r.marker_xyz);
  d["plane"] = r.plane;
  d["source"] = r.source;
  d["dropped_at"] = r.dropped_at;
  Eigen::MatrixXd outline(r.predicted_outline.size(), 2);
  for (std::size_t i = 0; i < r.predicted_outline.size(); ++i) outline.row(i) = r.predicted_outline[i].transpose();
  d["predicted_outline"] = outline;
  d["corner_px"] = rows_of(r.corner_px);
  d["corner_xyz"] = rows_of(r.corner_xyz);
  return d;
}

void bind_mapping(py::module_& m) {
  m.attr("HESSIAN_THRESHOLD") = mapping::kHessianThreshold;
  m.attr("SMALL_MARKER_HESSIAN_THRESHOLD") = mapping::kSmallMarkerHessianThreshold;
  py::enum_<mapping::Dropped>(m, "Dropped", "The stage that dropped a correspondence (result['dropped_at']).")
      .value("kept", mapping::Dropped::kept)
      .value("static_point", mapping::Dropped::static_point)
      .value("outside_marker", mapping::Dropped::outside_marker)
      .value("off_plane", mapping::Dropped::off_plane)
      .value("reprojection", mapping::Dropped::reprojection)
      .def_property_readonly("description", [](mapping::Dropped d) { return mapping::to_string(d); });

  py::class_<mapping::ReferenceMap>(m, "ReferenceMap",
                                    "SURF features of a virtual photograph of the marker, each with its exact 3D "
                                    "position in the marker frame (mm).")
      .def_property_readonly("size", [](const mapping::ReferenceMap& r) { return r.points.size(); })
      .def_readonly("detected", &mapping::ReferenceMap::detected)
      .def_property_readonly("xy", [](const mapping::ReferenceMap& r) {
        Eigen::MatrixX2d xy(r.features.features.size(), 2);
        for (std::size_t i = 0; i < r.features.features.size(); ++i)
          xy.row(i) << r.features.features[i].x, r.features.features[i].y;
        return xy;
      })
      .def_property_readonly("marker_xyz", [](const mapping::ReferenceMap& r) {
        Eigen::MatrixX3d xyz(r.points.size(), 3);
        for (std::size_t i = 0; i < r.points.size(); ++i) xyz.row(i) = r.points[i].marker_xyz.transpose();
        return xyz;
      })
      .def_property_readonly("camera_from_marker",
                             [](const mapping::ReferenceMap& r) { return matrix(r.camera_from_marker); })
      .def_property_readonly("surface_pixels", [](const mapping::ReferenceMap& r) { return r.surface.size(); },
                             "Textured marker pixels kept for photometric alignment.");

  m.def(
      "build_reference_map",
      [](const Setup& setup, const py::array& image, const py::object& marker_mask, const Values& joints,
         double hessian_threshold) {
        const KinematicTree tree(setup);
        return reference_from(setup, tree, image, marker_mask, joints, hessian_threshold);
      },
      py::arg("setup"), py::arg("image"), py::arg("marker_mask") = py::none(), py::arg("joints") = Values{},
      py::arg("hessian_threshold") = mapping::kHessianThreshold,
      "The reference map of a virtual photograph taken at `joints` (the marker's pose follows from the "
      "kinematics). marker_mask (bool/uint8, the image's shape) excludes occluded marker pixels.");

  py::class_<PyMapper>(m, "FrameMapper",
                       "The mapping's per-frame core: captured frame in, joint values out. process() returns a "
                       "dict: status (tracked / low_confidence / lost), message, joints, poses, reprojection_px, "
                       "matches, inliers and the correspondences at each filter for debugging.")
      .def(py::init([](const Setup& setup, const mapping::ReferenceMap& reference, const Values& joints,
                       bool frame_to_frame, int corner_passes, double hessian_threshold, double max_jump_mm,
                       bool photometric, bool anisotropic_blur, int noise_bands, bool response_exponent) {
             auto p = std::make_unique<PyMapper>();
             p->setup = setup;
             const KinematicTree tree(setup);
             mapping::MapperOptions options;
             options.frame_to_frame = frame_to_frame;
             options.corner_passes = corner_passes;
             options.surf.hessian_threshold = hessian_threshold;
             options.max_jump_mm = max_jump_mm;
             options.photometric = photometric;
             options.photometric_alignment.anisotropic_blur = anisotropic_blur;
             options.photometric_alignment.response_exponent = response_exponent;
             if (noise_bands < 1) throw InvalidInput("FrameMapper: noise_bands must be at least 1");
             options.photometric_alignment.noise_bands.bands = noise_bands;
             p->mapper = std::make_unique<mapping::FrameMapper>(p->setup, reference, configuration(tree, joints), options);
             return p;
           }),
           py::arg("setup"), py::arg("reference"), py::arg("joints") = Values{}, py::arg("frame_to_frame") = true,
           py::arg("corner_passes") = 2, py::arg("hessian_threshold") = mapping::kHessianThreshold, py::arg("max_jump_mm") = 3.0,
           py::arg("photometric") = true, py::arg("anisotropic_blur") = true,
           py::arg("noise_bands") = mapping::NoiseBandsOptions{}.bands,
           py::arg("response_exponent") = mapping::PhotometricOptions{}.response_exponent)
      .def_property_readonly("joints", [](const PyMapper& p) {
        return named(p.mapper->kinematics(), p.mapper->configuration());
      }, "The last good configuration.")
      .def_property_readonly("solved_joints", [](const PyMapper& p) { return p.mapper->solved_joints(); })
      .def("reset", [](PyMapper& p, const Values& joints) {
        p.mapper->reset(configuration(p.mapper->kinematics(), joints));
      }, py::arg("joints"))
      .def("set_reference", [](PyMapper& p, const mapping::ReferenceMap& r) { p.mapper->set_reference(r); })
      .def(
          "build_reference",
          [](PyMapper& p, const py::array& image, const py::object& mask, const Values& joints,
             double hessian_threshold) {
            return reference_from(p.setup, p.mapper->kinematics(), image, mask, joints, hessian_threshold);
          },
          py::arg("image"), py::arg("marker_mask") = py::none(), py::arg("joints") = Values{},
          py::arg("hessian_threshold") = mapping::kHessianThreshold)
      .def(
          "process",
          [](PyMapper& p, const py::array& frame) {
            const GrayImage gray = to_gray(frame);
            mapping::FrameResult r;
            {
              py::gil_scoped_release release;
              r = p.mapper->process(gray);
            }
            return result_dict(p.mapper->kinematics(), r);
          },
          py::arg("frame"), "Maps one captured frame (2-D uint8, uint16 or float32).")
      .def(
          "process_with_render_loop",
          [](PyMapper& p, const py::array& frame, const py::function& render, int max_renders, int settled_takes) {
            if (max_renders < 0) throw InvalidInput("process_with_render_loop: max_renders must be 0 or more");
            if (settled_takes < 0) throw InvalidInput("process_with_render_loop: settled_takes must be 0 or more");
            const GrayImage gray = to_gray(frame);
            const KinematicTree& tree = p.mapper->kinematics();
            // render(joints) -> (image, marker_mask or None), both numpy: the twin's camera at
            // joints; render(joints, take=k), k > 0, the same view with its own Monte Carlo seeds.
            const mapping::Renderer renderer = [&](const Configuration& q, int take) {
              const py::object rendered = take == 0 ? render(named(tree, q)) : render(named(tree, q), py::arg("take") = take);
              const py::tuple out = rendered.cast<py::tuple>();
              const py::array image = out[0].cast<py::array>();
              mapping::VirtualView view{to_gray(image), {}};
              if (out.size() > 1) view.marker_mask = optional_mask(out[1], view.image.width(), view.image.height());
              return view;
            };
            mapping::RenderLoopOptions options;
            options.max_renders = max_renders;
            options.settled_takes = settled_takes;
            const mapping::RenderLoopResult r = mapping::map_with_render_loop(*p.mapper, gray, renderer, options);
            py::dict d = result_dict(tree, r.frame);
            d["renders"] = r.renders;
            d["takes"] = r.takes;
            d["reprojection_per_pass_px"] = r.reprojection_px;
            d["disparity_per_pass"] = r.disparity;
            return d;
          },
          py::arg("frame"), py::arg("render"), py::arg("max_renders") = 3, py::arg("settled_takes") = 0,
          "process(), then corrected against renders of the twin at the estimate until it settles; with "
          "settled_takes, the best pass's view rendered that many times more (render(joints, take=k)), "
          "averaged in linear radiance, and the frame matched against the mean.");
}

}  // namespace semtwin::python
