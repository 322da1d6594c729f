#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "joint_values.hpp"
#include "core/error.hpp"
#include "kinematics/inverse_kinematics.hpp"
#include "kinematics/kinematic_tree.hpp"

namespace py = pybind11;

namespace semtwin::python {

using Values = JointValues;

void bind_kinematics(py::module_& m) {
  py::class_<InverseKinematicsResult>(m, "InverseKinematicsResult")
      .def_readonly("position_error_mm", &InverseKinematicsResult::position_error_mm)
      .def_readonly("rotation_error_deg", &InverseKinematicsResult::rotation_error_deg)
      .def_readonly("iterations", &InverseKinematicsResult::iterations)
      .def_readonly("converged", &InverseKinematicsResult::converged)
      .def_readonly("at_limit", &InverseKinematicsResult::at_limit)
      .def_readonly("configuration", &InverseKinematicsResult::q);

  py::class_<KinematicTree>(m, "KinematicTree",
                            "Forward kinematics of a set-up's joint tree. Joint values are dicts "
                            "{name: mm or degrees}; joints not named stay at home.")
      .def(py::init<const Setup&>(), py::arg("setup"))
      .def_property_readonly("joint_names", &KinematicTree::joint_names)
      .def_property_readonly("body_names", &KinematicTree::body_names)
      .def_property_readonly("frame_names", &KinematicTree::frame_names)
      .def("joints_moving", &KinematicTree::joints_moving, py::arg("frame"),
           "The movable joints between the chamber and a frame, root first.")
      .def("home", [](const KinematicTree& t) { return named(t, t.home()); })
      .def(
          "check",
          [](const KinematicTree& t, const Values& v, const std::optional<Values>& base) {
            t.check_limits(configuration(t, v, base));
          },
          py::arg("joints"), py::arg("base") = std::nullopt,
          "Raises ValueError naming the first joint that is unknown, not finite or out of range.")
      .def(
          "validate",
          [](const KinematicTree& t, const Values& v, const std::optional<Values>& base) {
            return named(t, t.validated(configuration(t, v, base)));
          },
          py::arg("joints"), py::arg("base") = std::nullopt,
          "The full configuration, checked against the limits and snapped to each joint's step.")
      .def(
          "quantise",
          [](const KinematicTree& t, const Values& v, const std::optional<Values>& base) {
            return named(t, t.quantised(configuration(t, v, base)));
          },
          py::arg("joints"), py::arg("base") = std::nullopt)
      .def(
          "forward",
          [](const KinematicTree& t, const Values& v, const std::optional<Values>& base) {
            const Configuration q = configuration(t, v, base);
            std::map<std::string, Eigen::Matrix4d> poses;
            const auto bodies = t.chamber_from_bodies(q);
            for (std::size_t i = 0; i < bodies.size(); ++i) poses[t.body_names()[i]] = bodies[i].matrix();
            for (const std::string& f : t.frame_names()) poses[f] = t.chamber_from_frame(f, q).matrix();
            return poses;
          },
          py::arg("joints") = Values{}, py::arg("base") = std::nullopt,
          "chamber_from_X (4x4, mm) for every body and named frame.")
      .def(
          "chamber_from_frame",
          [](const KinematicTree& t, const std::string& frame, const Values& v, const std::optional<Values>& base) {
            return t.chamber_from_frame(frame, configuration(t, v, base)).matrix();
          },
          py::arg("frame"), py::arg("joints") = Values{}, py::arg("base") = std::nullopt)
      .def(
          "chamber_from_body",
          [](const KinematicTree& t, const std::string& body, const Values& v, const std::optional<Values>& base) {
            return t.chamber_from_body(body, configuration(t, v, base)).matrix();
          },
          py::arg("body"), py::arg("joints") = Values{}, py::arg("base") = std::nullopt)
      .def(
          "chamber_from_camera",
          [](const KinematicTree& t, const Values& v, const std::optional<Values>& base) {
            return t.chamber_from_camera(configuration(t, v, base)).matrix();
          },
          py::arg("joints") = Values{}, py::arg("base") = std::nullopt,
          "The camera's pose, OpenCV camera axes (x right, y down, z forward).")
      .def(
          "camera_from_frame",
          [](const KinematicTree& t, const std::string& frame, const Values& v, const std::optional<Values>& base) {
            return t.camera_from_frame(frame, configuration(t, v, base)).matrix();
          },
          py::arg("frame"), py::arg("joints") = Values{}, py::arg("base") = std::nullopt,
          "A frame's pose in the camera's (4x4, mm; for the marker: camera_from_marker).")
      .def(
          "displacement",
          [](const KinematicTree& t, const std::string& frame, const Values& a, const Values& b) {
            const KinematicTree::Displacement d =
                t.displacement(frame, configuration(t, a, std::nullopt), configuration(t, b, std::nullopt));
            return py::make_tuple(d.mm, d.deg);
          },
          py::arg("frame"), py::arg("a"), py::arg("b"),
          "How far the frame moves from configuration a to b: (mm of its origin, degrees of its turn).")
      .def(
          "solve_inverse_kinematics",
          [](const KinematicTree& t, const std::string& frame, const Eigen::Matrix4d& target,
             const std::vector<std::string>& joints, const Values& seed, double length_scale_mm, bool quantise) {
            Eigen::Isometry3d target_pose;
            target_pose.matrix() = target;
            InverseKinematicsOptions options;
            options.length_scale_mm = length_scale_mm;
            options.quantise = quantise;
            InverseKinematicsResult r =
                solve_inverse_kinematics(t, frame, target_pose, joints, configuration(t, seed, std::nullopt), options);
            return std::make_pair(named(t, r.q), r);
          },
          py::arg("frame"), py::arg("chamber_from_target"), py::arg("joints"), py::arg("seed") = Values{},
          py::arg("length_scale_mm") = 10.0, py::arg("quantise") = true,
          "Least-squares values of `joints` bringing `frame` to the target pose, within limits. "
          "Returns (joint values dict, InverseKinematicsResult).");
}

}  // namespace semtwin::python
