#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "setup/setup.hpp"

namespace py = pybind11;

namespace semtwin::python {

namespace {

Eigen::Matrix4d matrix(const Eigen::Isometry3d& t) { return t.matrix(); }

const char* shape_type_name(ShapeType t) {
  switch (t) {
    case ShapeType::Box: return "box";
    case ShapeType::Cylinder: return "cylinder";
    case ShapeType::Cone: return "cone";
    case ShapeType::Sphere: return "sphere";
    case ShapeType::Mesh: return "mesh";
  }
  return "?";
}

const char* joint_type_name(JointType t) {
  switch (t) {
    case JointType::Fixed: return "fixed";
    case JointType::Prismatic: return "prismatic";
    case JointType::Revolute: return "revolute";
  }
  return "?";
}

const char* light_type_name(LightType t) {
  switch (t) {
    case LightType::Point: return "point";
    case LightType::Area: return "area";
    case LightType::Spot: return "spot";
  }
  return "?";
}

Eigen::MatrixX3d rows(const std::vector<Eigen::Vector3d>& points) {
  Eigen::MatrixX3d m(points.size(), 3);
  for (std::size_t i = 0; i < points.size(); ++i) m.row(i) = points[i].transpose();
  return m;
}

}  // namespace

void bind_setup(py::module_& m) {
  py::class_<Material>(m, "Material", "Surface hints for the renderer (linear RGB in [0, 1]).")
      .def_readonly("name", &Material::name)
      .def_readonly("color", &Material::color)
      .def_readonly("roughness", &Material::roughness)
      .def_readonly("metallic", &Material::metallic)
      .def_readonly("emission", &Material::emission);

  py::class_<Shape>(m, "Shape", "One solid of a body, in the body's frame (mm).")
      .def_property_readonly("type", [](const Shape& s) { return shape_type_name(s.type); })
      .def_readonly("size", &Shape::size)
      .def_readonly("radius", &Shape::radius)
      .def_readonly("radius_top", &Shape::radius_top)
      .def_readonly("height", &Shape::height)
      .def_readonly("mesh_file", &Shape::mesh_file)
      .def_readonly("mesh_scale", &Shape::mesh_scale)
      .def_property_readonly("body_from_shape", [](const Shape& s) { return matrix(s.body_from_shape); })
      .def_readonly("material", &Shape::material);

  py::class_<Body>(m, "Body")
      .def_readonly("name", &Body::name)
      .def_readonly("role", &Body::role)
      .def_readonly("shapes", &Body::shapes);

  py::class_<Joint>(m, "Joint", "parent_from_child = parent_from_joint * motion(axis, value); mm or degrees.")
      .def_readonly("name", &Joint::name)
      .def_property_readonly("type", [](const Joint& j) { return joint_type_name(j.type); })
      .def_readonly("parent", &Joint::parent)
      .def_readonly("child", &Joint::child)
      .def_property_readonly("parent_from_joint", [](const Joint& j) { return matrix(j.parent_from_joint); })
      .def_readonly("axis", &Joint::axis)
      .def_readonly("lower", &Joint::lower)
      .def_readonly("upper", &Joint::upper)
      .def_readonly("step", &Joint::step)
      .def_readonly("home", &Joint::home)
      .def_readonly("wraps", &Joint::wraps)
      .def_property_readonly("movable", &Joint::movable)
      .def_property_readonly("unit", &Joint::unit);

  py::class_<Frame>(m, "Frame")
      .def_readonly("name", &Frame::name)
      .def_readonly("body", &Frame::body)
      .def_property_readonly("body_from_frame", [](const Frame& f) { return matrix(f.body_from_frame); });

  py::class_<Camera>(m, "Camera", "Pinhole camera, OpenCV frame (x right, y down, z forward), pixel centres at integers.")
      .def_readonly("name", &Camera::name)
      .def_readonly("body", &Camera::body)
      .def_property_readonly("body_from_camera", [](const Camera& c) { return matrix(c.body_from_camera); })
      .def_readonly("width", &Camera::width)
      .def_readonly("height", &Camera::height)
      .def_readonly("focal_length_mm", &Camera::focal_length_mm)
      .def_readonly("pixel_pitch_mm", &Camera::pixel_pitch_mm)
      .def_readonly("principal_point_px", &Camera::principal_point_px)
      .def_readonly("distortion", &Camera::distortion)
      .def_readonly("frame_rate_hz", &Camera::frame_rate_hz)
      .def_readonly("clip_start_mm", &Camera::clip_start_mm)
      .def_readonly("clip_end_mm", &Camera::clip_end_mm)
      .def_property_readonly("sensor_size_mm", &Camera::sensor_size_mm)
      .def_property_readonly("K", &Camera::K, "Intrinsic matrix in pixels (OpenCV convention).");

  py::class_<Marker>(m, "Marker", "Marker frame: origin at the plate's top-face centre, z out of the plate.")
      .def_readonly("body", &Marker::body)
      .def_readonly("plate", &Marker::plate)
      .def_readonly("rows", &Marker::rows)
      .def_readonly("cols", &Marker::cols)
      .def_readonly("cube_size", &Marker::cube_size)
      .def_readonly("cube_gap", &Marker::cube_gap)
      .def_property_readonly("cube_top_centres", [](const Marker& mk) { return rows(mk.cube_top_centres()); })
      .def_property_readonly("plate_corners", [](const Marker& mk) {
        const auto c = mk.plate_corners();
        return rows({c.begin(), c.end()});
      });

  py::class_<Light>(m, "Light", "Shines along its frame's +z.")
      .def_readonly("name", &Light::name)
      .def_property_readonly("type", [](const Light& l) { return light_type_name(l.type); })
      .def_readonly("body", &Light::body)
      .def_property_readonly("body_from_light", [](const Light& l) { return matrix(l.body_from_light); })
      .def_readonly("power_w", &Light::power_w)
      .def_readonly("size_mm", &Light::size_mm)
      .def_readonly("color", &Light::color);

  py::class_<BodyPair>(m, "BodyPair", "A pair of bodies in the set-up's collision section.")
      .def_readonly("a", &BodyPair::a)
      .def_readonly("b", &BodyPair::b)
      .def_readonly("reason", &BodyPair::reason)
      .def_readonly("distance_mm", &BodyPair::distance_mm);

  py::class_<CollisionSettings>(m, "CollisionSettings",
                                "Allow-list of body pairs never checked (besides a joint's two sides) and "
                                "proximity warning distances (mm).")
      .def_readonly("warning_distance_mm", &CollisionSettings::warning_distance_mm)
      .def_readonly("allowed", &CollisionSettings::allowed)
      .def_readonly("warnings", &CollisionSettings::warnings);

  py::class_<Actuator>(m, "Actuator", "A motorised joint: its drive, speed, largest command and controller channel.")
      .def_readonly("joint", &Actuator::joint)
      .def_property_readonly("drive", [](const Actuator& a) { return std::string(to_string(a.drive)); })
      .def_readonly("steps_per_s", &Actuator::steps_per_s)
      .def_readonly("max_steps_per_command", &Actuator::max_steps_per_command)
      .def_readonly("channel", &Actuator::channel)
      .def_readonly("travel_error", &Actuator::travel_error, "1 sigma of a counted move, a fraction of its travel")
      .def_readonly("reversal_error_steps", &Actuator::reversal_error_steps,
                    "1 sigma more, in steps, when a move reverses the last one (backlash)")
      .def_readonly("drift_per_s", &Actuator::drift_per_s,
                    "1 sigma of the joint's drift while the drive stands, joint units per second");

  py::class_<Setup>(m, "Setup", "A validated set-up description (mm, degrees).")
      .def_readonly("name", &Setup::name)
      .def_readonly("source_path", &Setup::source_path)
      .def_readonly("materials", &Setup::materials)
      .def_readonly("bodies", &Setup::bodies)
      .def_readonly("joints", &Setup::joints, "Joints ordered parents first.")
      .def_readonly("frames", &Setup::frames)
      .def_readonly("camera", &Setup::camera)
      .def_readonly("marker", &Setup::marker)
      .def_readonly("lights", &Setup::lights)
      .def_readonly("collision", &Setup::collision)
      .def_readonly("actuators", &Setup::actuators, "The motorised joints (empty: everything moves by hand).")
      .def("material", [](const Setup& s, const std::string& n) {
        const Material* mat = s.find_material(n);
        if (!mat) throw py::key_error("no material named '" + n + "'");
        return *mat;
      });

  m.def("load_setup", &load_setup, py::arg("path"),
        "Reads and validates a set-up file; ValueError names the bad field.");
  m.def("parse_setup", &parse_setup, py::arg("text"), py::arg("base_dir") = ".",
        py::arg("source_name") = "<string>", "Parses a set-up description from a JSON string.");
}

}  // namespace semtwin::python
