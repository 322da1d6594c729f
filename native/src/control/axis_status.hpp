// What an actuator reports about one axis (actuators.hpp), on its own so that the protocol's
// reply parsers (protocol_replies.hpp) need nothing of the set-up.
#pragma once

#include <string>

namespace semtwin::control {

enum class MotionState { idle, moving, done, fault };
const char* to_string(MotionState state);

struct AxisStatus {
  MotionState state = MotionState::idle;
  long long counted_steps = 0;  // the driver's own count since its zero
  std::string message;          // why, for a fault (or an emergency stop)
};

}  // namespace semtwin::control
