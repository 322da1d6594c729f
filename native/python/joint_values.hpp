// Joint values as Python speaks them, {name: mm or degrees}, and the core's configurations.
#pragma once

#include <map>
#include <optional>
#include <stdexcept>
#include <string>

#include "kinematics/kinematic_tree.hpp"

namespace semtwin::python {

using JointValues = std::map<std::string, double>;

// Home, then `base` (if any), then `values`; unknown names throw InvalidInput.
inline Configuration configuration(const KinematicTree& tree, const JointValues& values,
                                   const std::optional<JointValues>& base = std::nullopt) {
  Configuration q = tree.home();
  if (base) q = tree.with(q, *base);
  return tree.with(q, values);
}

inline JointValues named(const KinematicTree& tree, const Configuration& q) {
  if (q.size() != tree.dof())
    throw std::logic_error("a configuration of " + std::to_string(q.size()) + " values for " +
                           std::to_string(tree.dof()) + " joints");
  JointValues out;
  for (int i = 0; i < tree.dof(); ++i) out[tree.joint_names()[i]] = q[i];
  return out;
}

}  // namespace semtwin::python
