#include "control/actuators.hpp"

#include <cmath>
#include <cstdlib>

#include "core/error.hpp"
#include "kinematics/kinematic_tree.hpp"

namespace semtwin::control {

const char* to_string(MotionState state) {
  switch (state) {
    case MotionState::idle: return "idle";
    case MotionState::moving: return "moving";
    case MotionState::done: return "done";
    case MotionState::fault: return "fault";
  }
  return "?";
}

std::vector<Axis> actuated_axes(const Setup& setup) {
  if (setup.actuators.empty())
    throw InvalidInput(setup.source_path + ": the set-up declares no actuators (nothing is motorised; see "
                       "docs/setup-schema.md, 'actuators')");
  const KinematicTree tree(setup);
  std::vector<Axis> out;
  for (const Actuator& act : setup.actuators) {
    const Joint* j = setup.find_joint(act.joint);
    Axis a;
    a.joint = act.joint;
    a.joint_index = tree.joint_index(act.joint);
    a.actuator = act;
    a.step = j->step;
    a.lower = j->lower;
    a.upper = j->upper;
    a.home = j->home;
    a.wraps = j->wraps;
    a.unit = j->unit();
    out.push_back(a);
  }
  return out;
}

Actuators::Actuators(const Setup& setup) : axes_(actuated_axes(setup)) {}

const Axis& Actuators::axis(const std::string& joint) const {
  for (const Axis& a : axes_)
    if (a.joint == joint) return a;
  throw InvalidInput("joint '" + joint + "' is not actuated in this set-up");
}

void Actuators::check_command(const Axis& a, long long counted, long long steps) const {
  if (std::llabs(steps) > a.actuator.max_steps_per_command)
    throw InvalidInput("joint '" + a.joint + "': a command of " + std::to_string(steps) + " steps exceeds its " +
                       std::to_string(a.actuator.max_steps_per_command) + " steps per command");
  if (a.wraps) return;
  const double value = a.home + static_cast<double>(counted + steps) * a.step;
  if (value < a.lower - 0.5 * a.step || value > a.upper + 0.5 * a.step)
    throw InvalidInput("joint '" + a.joint + "': " + std::to_string(steps) + " steps would take it to " +
                       std::to_string(value) + " " + a.unit + ", outside its limits [" + std::to_string(a.lower) +
                       ", " + std::to_string(a.upper) + "]");
}

void Actuators::move_to(const std::string& joint, double target) {
  const Axis& a = axis(joint);
  double delta = target - counted_value(joint);
  if (a.wraps) delta = std::remainder(delta, 360.0);
  long long steps = std::llround(delta / a.step);
  while (steps != 0) {  // in commands no larger than the actuator takes
    const long long n = std::max<long long>(-a.actuator.max_steps_per_command,
                                            std::min<long long>(a.actuator.max_steps_per_command, steps));
    move_steps(joint, n);
    steps -= n;
    // A move that outlasts twice its time at the actuator's rate (and a second) never ends.
    const double deadline = now_s() + 2.0 * static_cast<double>(std::llabs(n)) / a.actuator.steps_per_s + 1.0;
    AxisStatus st;
    while ((st = status(joint)).state == MotionState::moving) {
      if (now_s() > deadline) {
        stop(joint);
        throw Error("joint '" + joint + "': a move of " + std::to_string(n) + " steps did not end in time");
      }
      wait_s(0.001);
    }
    if (st.state == MotionState::fault) throw Error("joint '" + joint + "': " + st.message);
  }
}

void Actuators::stop_all() {
  for (const Axis& a : axes_) stop(a.joint);
}

double Actuators::counted_value(const std::string& joint) {
  const Axis& a = axis(joint);
  double v = a.home + static_cast<double>(status(joint).counted_steps) * a.step;
  if (a.wraps) v = std::fmod(std::fmod(v - a.lower, 360.0) + 360.0, 360.0) + a.lower;
  return v;
}

bool Actuators::any_moving() {
  for (const Axis& a : axes_)
    if (status(a.joint).state == MotionState::moving) return true;
  return false;
}

}  // namespace semtwin::control
