#include "bindings.hpp"

PYBIND11_MODULE(_native, m) {
  m.doc() = "semtwin's C++ core: set-up, kinematics, features and geometry (mm, degrees).";
  semtwin::python::bind_errors(m);
  semtwin::python::bind_setup(m);
  semtwin::python::bind_kinematics(m);
  semtwin::python::bind_sensor(m);
  semtwin::python::bind_geometry(m);
  semtwin::python::bind_features(m);
  semtwin::python::bind_mapping(m);
  semtwin::python::bind_collision(m);
  semtwin::python::bind_render(m);
  semtwin::python::bind_live(m);
  semtwin::python::bind_calibration(m);
  semtwin::python::bind_control(m);
}
