#include "control/protocol_replies.hpp"

#include <charconv>
#include <cstdio>
#include <vector>

namespace semtwin::control {

namespace {

// Words separated by single or repeated spaces (the protocol's only separator); `rest` is what
// follows the first `count` words, leading spaces dropped.
std::vector<std::string> words(const std::string& line, std::size_t count, std::string* rest) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (out.size() < count) {
    while (i < line.size() && line[i] == ' ') ++i;
    if (i == line.size()) break;
    const std::size_t end = line.find(' ', i);
    out.push_back(line.substr(i, end == std::string::npos ? std::string::npos : end - i));
    i = end == std::string::npos ? line.size() : end;
  }
  while (i < line.size() && line[i] == ' ') ++i;
  if (rest) *rest = line.substr(i);
  return out;
}

// A signed decimal that fits a long long: std::stoll would take "12abc" as 12 and throw a
// standard exception (not ours) for "-" or 20 digits.
bool parse_count(const std::string& text, long long* value) {
  if (text.empty()) return false;
  const char* first = text.data();
  const char* last = first + text.size();
  if (*first == '+') return false;
  const auto [end, ec] = std::from_chars(first, last, *value);
  return ec == std::errc() && end == last;
}

}  // namespace

std::string printable_reply(const std::string& reply) {
  std::string out;
  for (unsigned char c : reply) {
    if (out.size() >= 200) {
      out += "...";
      break;
    }
    if (c >= 0x20 && c < 0x7f) {
      out += char(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
  return out;
}

HelloReply parse_hello_reply(const std::string& reply) {
  HelloReply r;
  std::string rest;
  const std::vector<std::string> w = words(reply, 2, &rest);
  if (w.size() < 2 || w[0] != "HELLO" || w[1] != "1") {
    r.error = "expected 'HELLO 1 <name>', got '" + printable_reply(reply) + "'";
    return r;
  }
  r.controller = printable_reply(rest);
  return r;
}

StatusReply parse_status_reply(const std::string& reply, const std::string& channel) {
  StatusReply r;
  std::string rest;
  const std::vector<std::string> w = words(reply, 4, &rest);
  const std::string shown = "malformed reply '" + printable_reply(reply) + "'";
  if (w.size() < 3 || w[0] != "STATUS" || w[1] != channel) {
    r.error = shown + " (expected 'STATUS " + channel + " <state> <steps>')";
    return r;
  }
  const std::string& state = w[2];
  if (state == "IDLE") r.status.state = MotionState::idle;
  else if (state == "MOVING") r.status.state = MotionState::moving;
  else if (state == "DONE") r.status.state = MotionState::done;
  else if (state == "FAULT") r.status.state = MotionState::fault;
  else {
    r.error = shown + " (unknown state '" + printable_reply(state) + "')";
    return r;
  }
  if (w.size() < 4 || !parse_count(w[3], &r.status.counted_steps)) {
    r.error = shown + " (the step count is not a whole number)";
    return r;
  }
  r.status.message = printable_reply(rest);
  return r;
}

bool is_refusal(const std::string& reply, std::string* reason) {
  if (reply != "ERR" && reply.rfind("ERR ", 0) != 0) return false;
  std::string rest;
  words(reply, 1, &rest);
  *reason = rest.empty() ? "(no reason given)" : printable_reply(rest);
  return true;
}

}  // namespace semtwin::control
