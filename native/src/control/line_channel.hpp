// The actuator text protocol's transport (text_protocol.hpp): newline-terminated lines over a
// file descriptor, a connected TCP socket or a serial port.
#pragma once

#include <string>
#include <utility>

namespace semtwin::control {

// A line stream over a file descriptor (a connected socket or a serial port).
class LineChannel {
 public:
  // "tcp:HOST:PORT" or "serial:PATH[:BAUD]" (default 115200 baud, 8N1, raw). Throws Error when it
  // cannot connect or open, InvalidInput for a spec of another form.
  static LineChannel open(const std::string& spec, double connect_timeout_s = 2.0);
  LineChannel() = default;
  explicit LineChannel(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  LineChannel(LineChannel&& other) noexcept;
  LineChannel& operator=(LineChannel&& other) noexcept;
  LineChannel(const LineChannel&) = delete;
  LineChannel& operator=(const LineChannel&) = delete;
  ~LineChannel();

  void send_line(const std::string& line);            // Error when the peer is gone
  std::string read_line(double timeout_s);            // without the newline; Error on timeout or a closed peer
  const std::string& name() const { return name_; }
  bool is_open() const { return fd_ >= 0; }
  void close();

 private:
  int fd_ = -1;
  std::string name_;
  std::string buffer_;
};

}  // namespace semtwin::control
