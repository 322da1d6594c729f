// The mapper's per-frame result as the Python dict FrameMapper.process() returns (bind_mapping.cpp);
// the live engine's results carry the same dict.
#pragma once

#include <pybind11/pybind11.h>

#include "kinematics/kinematic_tree.hpp"
#include "mapping/frame_mapper.hpp"

namespace semtwin::python {

pybind11::dict result_dict(const KinematicTree& tree, const mapping::FrameResult& r);

}  // namespace semtwin::python
