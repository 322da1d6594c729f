// The controller's replies of the actuator text protocol (docs/control.md), parsed apart from the
// connection so that they can be tested and fuzzed on their own. Each parser returns what the
// reply says or, for a reply that does not parse, `error` says why ("" when it parsed); the driver
// turns that into a protocol failure. Nothing here throws.
#pragma once

#include <string>

#include "control/axis_status.hpp"

namespace semtwin::control {

struct HelloReply {
  std::string controller;  // "HELLO 1 <controller name>": the name, may be empty
  std::string error;
};
// The greeting's reply for protocol version 1 (exactly that version token).
HelloReply parse_hello_reply(const std::string& reply);

struct StatusReply {
  AxisStatus status;
  std::string error;
};
// "STATUS <channel> IDLE|MOVING|DONE|FAULT <counted steps> [message]" for the channel asked about;
// the count a whole number that fits 64 bits, written as an optional '-' and decimal digits.
StatusReply parse_status_reply(const std::string& reply, const std::string& channel);

// True for "ERR" or "ERR <reason>": the controller refused the command; *reason is the reason or
// "(no reason given)". Any other reply (also "ERROR ...") is not a refusal.
bool is_refusal(const std::string& reply, std::string* reason);

// Printable form of a reply for an error message: bytes outside printable ASCII as \xNN, at most
// 200 characters (a controller's garbage must not make an unreadable, or non-UTF-8, message).
std::string printable_reply(const std::string& reply);

}  // namespace semtwin::control
