// Architecture B's hands: the motorised joints of a set-up (its `actuators`), driven in steps.
// One interface for every driver (the simulated plant, the text-protocol driver of real
// controllers), so the closed-loop controller never knows which it drives.
//
//   Actuators& a = plant;                 // or a TextProtocolActuators
//   a.move_steps("stage.x", 250);         // queued; a.status("stage.x").state is moving, then done
//   a.wait_s(0.02);                       // let time pass on the actuators' clock
//   a.emergency_stop();                   // every axis at once; moves refused until reset()
//
// Positions are counted steps from the actuator's zero (the joint's home when it started): what
// an open-loop controller believes, not where the joint is.
#pragma once

#include <string>
#include <vector>

#include "control/axis_status.hpp"
#include "setup/setup.hpp"

namespace semtwin::control {

// An actuated joint as the set-up declares it: its step and limits are the joint's own.
struct Axis {
  std::string joint;
  int joint_index = -1;  // in the set-up's kinematic configuration
  Actuator actuator;
  double step = 0, lower = 0, upper = 0, home = 0;
  bool wraps = false;
  const char* unit = "mm";
};

// The set-up's actuated joints in declaration order; throws InvalidInput when it declares none.
std::vector<Axis> actuated_axes(const Setup& setup);

class Actuators {
 public:
  explicit Actuators(const Setup& setup);
  virtual ~Actuators() = default;

  const std::vector<Axis>& axes() const { return axes_; }
  const Axis& axis(const std::string& joint) const;  // InvalidInput for a joint not actuated

  // Move by n steps (negative: backwards). InvalidInput when |n| exceeds the actuator's
  // max_steps_per_command or the counted position would leave the joint's limits; Error when the
  // driver refuses (emergency stop, fault, lost connection).
  virtual void move_steps(const std::string& joint, long long steps) = 0;
  // Move to a value of the joint (mm or degrees) by counted steps: open loop.
  void move_to(const std::string& joint, double target);
  virtual void stop(const std::string& joint) = 0;
  void stop_all();
  virtual void emergency_stop() = 0;
  virtual void reset() = 0;  // clears an emergency stop and faults
  virtual AxisStatus status(const std::string& joint) = 0;
  // Where the counted steps put the joint, in its units.
  double counted_value(const std::string& joint);
  bool any_moving();

  // The actuators' clock (s) and letting time pass on it: a simulation advances, hardware sleeps.
  virtual double now_s() = 0;
  virtual void wait_s(double seconds) = 0;

 protected:
  // Checks a command against the axis' bounds (throws InvalidInput); `counted` is its count now.
  void check_command(const Axis& a, long long counted, long long steps) const;

 private:
  std::vector<Axis> axes_;
};

}  // namespace semtwin::control
