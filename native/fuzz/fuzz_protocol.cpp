// Fuzzes what a controller sends the actuator text protocol's driver (control/line_channel.cpp,
// control/protocol_replies.cpp): the bytes come through a socket pair into LineChannel, as from a
// real connection, and each line is parsed as the driver parses it (the first as the greeting's
// reply, the others as STATUS replies for channel X and as possible refusals). A reply either
// parses or is refused with a reason; what the parsers hand on (names, messages, reasons) must be
// printable ASCII, and LineChannel may raise only semtwin::Error.
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "control/line_channel.hpp"
#include "control/protocol_replies.hpp"
#include "core/error.hpp"

namespace {

void expect_printable(const std::string& s, const char* what) {
  for (unsigned char c : s)
    if (c < 0x20 || c >= 0x7f) {
      std::fprintf(stderr, "%s holds byte 0x%02x: '%s'\n", what, c, s.c_str());
      std::abort();
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 16384) return -1;  // more than a socket pair's buffer holds without a reader
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) std::abort();
  std::size_t sent = 0;
  while (sent < size) {
    const ssize_t n = ::write(fds[1], data + sent, size - sent);
    if (n <= 0) std::abort();
    sent += std::size_t(n);
  }
  ::close(fds[1]);  // the controller hangs up after its bytes
  semtwin::control::LineChannel channel(fds[0], "fuzz");
  bool first = true;
  for (;;) {
    std::string line;
    try {
      line = channel.read_line(1.0);
    } catch (const semtwin::Error&) {
      break;  // the end of the bytes, or a line too long
    }
    if (line.find('\n') != std::string::npos) std::abort();
    if (first) {
      const auto hello = semtwin::control::parse_hello_reply(line);
      expect_printable(hello.error.empty() ? hello.controller : hello.error, "greeting");
      first = false;
      continue;
    }
    const auto status = semtwin::control::parse_status_reply(line, "X");
    if (status.error.empty()) expect_printable(status.status.message, "status message");
    else expect_printable(status.error, "status error");
    std::string reason;
    if (semtwin::control::is_refusal(line, &reason)) expect_printable(reason, "refusal");
  }
  return 0;
}
