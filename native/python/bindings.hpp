// One bind_<area> function per area of the core; module.cpp calls them all. Bindings convert and
// translate errors; they hold no logic of their own.
#pragma once

#include <pybind11/pybind11.h>

namespace semtwin::python {

void bind_errors(pybind11::module_& m);
void bind_setup(pybind11::module_& m);
void bind_kinematics(pybind11::module_& m);
void bind_sensor(pybind11::module_& m);
void bind_geometry(pybind11::module_& m);
void bind_features(pybind11::module_& m);
void bind_mapping(pybind11::module_& m);
void bind_collision(pybind11::module_& m);
void bind_render(pybind11::module_& m);
void bind_live(pybind11::module_& m);
void bind_calibration(pybind11::module_& m);
void bind_control(pybind11::module_& m);

}  // namespace semtwin::python
