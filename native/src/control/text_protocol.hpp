// Real controllers behind the actuator interface: a line-based text protocol over TCP or a serial
// port (the same code over a file descriptor). docs/control.md documents the protocol:
//
//   -> HELLO 1                          <- HELLO 1 <controller name>
//   -> MOVE <channel> <steps>           <- OK          (queued; steps signed)
//   -> STOP <channel>                   <- OK
//   -> ESTOP                            <- OK          (every axis, at once)
//   -> RESET                            <- OK
//   -> STATUS <channel>                 <- STATUS <channel> IDLE|MOVING|DONE|FAULT <counted steps> [message]
//   any command                         <- ERR <message>   (refused: the driver raises it)
//
// Every command waits for its reply. A reply that does not parse, no reply within the timeout or
// a dropped connection is a protocol failure: the driver sends ESTOP if it still can, refuses
// every later command with the same error, and raises Error naming the controller, the command
// and what went wrong. (A controller must stop its axes when its connection drops: the driver
// cannot tell it then.)
#pragma once

#include <chrono>
#include <string>

#include "control/actuators.hpp"
#include "control/line_channel.hpp"

namespace semtwin::control {

struct TextProtocolOptions {
  double reply_timeout_s = 0.5;
  double connect_timeout_s = 2.0;
};

class TextProtocolActuators : public Actuators {
 public:
  // Connects and greets (HELLO 1); channels are the set-up's `channel` names.
  TextProtocolActuators(const Setup& setup, const std::string& spec, const TextProtocolOptions& options = {});

  void move_steps(const std::string& joint, long long steps) override;
  void stop(const std::string& joint) override;
  void emergency_stop() override;
  void reset() override;
  AxisStatus status(const std::string& joint) override;
  double now_s() override;
  void wait_s(double seconds) override;

  const std::string& controller_name() const { return controller_; }
  const std::string& failure() const { return failure_; }  // the protocol failure, "" while healthy

 private:
  std::string transact(const std::string& command);  // the reply; raises on ERR and on failures
  [[noreturn]] void fail(const std::string& command, const std::string& what);

  LineChannel channel_;
  TextProtocolOptions options_;
  std::string spec_, controller_, failure_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace semtwin::control
