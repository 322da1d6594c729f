#include "control/text_protocol.hpp"

#include <thread>

#include "control/protocol_replies.hpp"
#include "core/error.hpp"

namespace semtwin::control {

TextProtocolActuators::TextProtocolActuators(const Setup& setup, const std::string& spec,
                                             const TextProtocolOptions& options)
    : Actuators(setup), options_(options), spec_(spec) {
  if (!(options.reply_timeout_s > 0) || !(options.connect_timeout_s > 0))
    throw InvalidInput("TextProtocolActuators: timeouts must be positive");
  channel_ = LineChannel::open(spec, options.connect_timeout_s);
  const HelloReply hello = parse_hello_reply(transact("HELLO 1"));
  if (!hello.error.empty()) fail("HELLO 1", hello.error);
  controller_ = hello.controller;
}

void TextProtocolActuators::fail(const std::string& command, const std::string& what) {
  failure_ = spec_ + ": " + what + " (after '" + command + "'); motion stopped";
  if (channel_.is_open()) {
    try {  // best effort: the controller may still listen
      channel_.send_line("ESTOP");
    } catch (const Error&) {
    }
    channel_.close();
  }
  throw Error(failure_);
}

std::string TextProtocolActuators::transact(const std::string& command) {
  if (!failure_.empty()) throw Error(failure_);
  std::string reply;
  try {
    channel_.send_line(command);
    reply = channel_.read_line(options_.reply_timeout_s);
  } catch (const Error& e) {
    const std::string what = e.what();
    fail(command, what.substr(what.find(": ") == std::string::npos ? 0 : what.find(": ") + 2));
  }
  std::string reason;
  if (is_refusal(reply, &reason)) throw Error(spec_ + ": the controller refused '" + command + "': " + reason);
  return reply;
}

void TextProtocolActuators::move_steps(const std::string& joint, long long steps) {
  const Axis& a = axis(joint);
  check_command(a, status(joint).counted_steps, steps);
  if (steps == 0) return;
  const std::string cmd = "MOVE " + a.actuator.channel + " " + std::to_string(steps);
  const std::string reply = transact(cmd);
  if (reply != "OK") fail(cmd, "malformed reply '" + printable_reply(reply) + "' (expected OK)");
}

void TextProtocolActuators::stop(const std::string& joint) {
  const std::string cmd = "STOP " + axis(joint).actuator.channel;
  const std::string reply = transact(cmd);
  if (reply != "OK") fail(cmd, "malformed reply '" + printable_reply(reply) + "' (expected OK)");
}

void TextProtocolActuators::emergency_stop() {
  const std::string reply = transact("ESTOP");
  if (reply != "OK") fail("ESTOP", "malformed reply '" + printable_reply(reply) + "' (expected OK)");
}

void TextProtocolActuators::reset() {
  const std::string reply = transact("RESET");
  if (reply != "OK") fail("RESET", "malformed reply '" + printable_reply(reply) + "' (expected OK)");
}

AxisStatus TextProtocolActuators::status(const std::string& joint) {
  const std::string& channel = axis(joint).actuator.channel;
  const std::string cmd = "STATUS " + channel;
  const StatusReply r = parse_status_reply(transact(cmd), channel);
  if (!r.error.empty()) fail(cmd, r.error);
  return r.status;
}

double TextProtocolActuators::now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

void TextProtocolActuators::wait_s(double seconds) {
  if (seconds > 0) std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}

}  // namespace semtwin::control
