#include "control/text_protocol.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>
#include <thread>

#include "core/error.hpp"

namespace semtwin::control {

namespace {

std::string errno_text() { return std::strerror(errno); }

int connect_tcp(const std::string& host, const std::string& port, double timeout_s, const std::string& spec) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0)
    throw Error(spec + ": cannot resolve '" + host + "': " + gai_strerror(rc));
  std::string why = "no address";
  for (addrinfo* a = found; a; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, a->ai_protocol);
    if (fd < 0) continue;
    if (::connect(fd, a->ai_addr, a->ai_addrlen) == 0 || errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      if (::poll(&p, 1, static_cast<int>(timeout_s * 1000)) == 1) {
        int err = 0;
        socklen_t len = sizeof err;
        ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
        if (err == 0) {
          freeaddrinfo(found);
          return fd;
        }
        why = std::strerror(err);
      } else {
        why = "no answer within " + std::to_string(timeout_s) + " s";
      }
    } else {
      why = errno_text();
    }
    ::close(fd);
  }
  freeaddrinfo(found);
  throw Error(spec + ": cannot connect: " + why);
}

speed_t baud_constant(int baud, const std::string& spec) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    default: throw InvalidInput(spec + ": unsupported baud rate " + std::to_string(baud) +
                                " (9600, 19200, 38400, 57600, 115200, 230400)");
  }
}

int open_serial(const std::string& path, int baud, const std::string& spec) {
  const speed_t speed = baud_constant(baud, spec);
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw Error(spec + ": cannot open '" + path + "': " + errno_text());
  termios t{};
  if (::tcgetattr(fd, &t) != 0) {
    const std::string why = errno_text();
    ::close(fd);
    throw Error(spec + ": '" + path + "' is not a serial port: " + why);
  }
  ::cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~(CSTOPB | PARENB);
  ::cfsetispeed(&t, speed);
  ::cfsetospeed(&t, speed);
  if (::tcsetattr(fd, TCSANOW, &t) != 0) {
    const std::string why = errno_text();
    ::close(fd);
    throw Error(spec + ": cannot configure '" + path + "': " + why);
  }
  return fd;
}

}  // namespace

LineChannel LineChannel::open(const std::string& spec, double connect_timeout_s) {
  if (spec.rfind("tcp:", 0) == 0) {
    const std::string rest = spec.substr(4);
    const std::size_t colon = rest.rfind(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size())
      throw InvalidInput("'" + spec + "': expected tcp:HOST:PORT");
    return LineChannel(connect_tcp(rest.substr(0, colon), rest.substr(colon + 1), connect_timeout_s, spec), spec);
  }
  if (spec.rfind("serial:", 0) == 0) {
    std::string path = spec.substr(7);
    int baud = 115200;
    const std::size_t colon = path.rfind(':');
    if (colon != std::string::npos) {
      const std::string b = path.substr(colon + 1);
      if (b.empty() || b.find_first_not_of("0123456789") != std::string::npos || b.size() > 7)
        throw InvalidInput("'" + spec + "': expected serial:PATH[:BAUD]");
      baud = std::stoi(b);
      path = path.substr(0, colon);
    }
    if (path.empty()) throw InvalidInput("'" + spec + "': expected serial:PATH[:BAUD]");
    return LineChannel(open_serial(path, baud, spec), spec);
  }
  throw InvalidInput("'" + spec + "': expected tcp:HOST:PORT or serial:PATH[:BAUD]");
}

LineChannel::LineChannel(LineChannel&& other) noexcept
    : fd_(other.fd_), name_(std::move(other.name_)), buffer_(std::move(other.buffer_)) {
  other.fd_ = -1;
}

LineChannel& LineChannel::operator=(LineChannel&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = other.fd_;
    name_ = std::move(other.name_);
    buffer_ = std::move(other.buffer_);
    other.fd_ = -1;
  }
  return *this;
}

LineChannel::~LineChannel() { close(); }

void LineChannel::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void LineChannel::send_line(const std::string& line) {
  if (fd_ < 0) throw Error(name_ + ": the connection is closed");
  const std::string out = line + "\n";
  std::size_t sent = 0;
  while (sent < out.size()) {
    const ssize_t n = ::send(fd_, out.data() + sent, out.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == ENOTSOCK) {  // a serial port
      const ssize_t w = ::write(fd_, out.data() + sent, out.size() - sent);
      if (w < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (w < 0) throw Error(name_ + ": the connection dropped (" + errno_text() + ")");
      sent += static_cast<std::size_t>(w);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, 100);
      continue;
    }
    if (n < 0) throw Error(name_ + ": the connection dropped (" + errno_text() + ")");
    sent += static_cast<std::size_t>(n);
  }
}

std::string LineChannel::read_line(double timeout_s) {
  if (fd_ < 0) throw Error(name_ + ": the connection is closed");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    const std::size_t nl = buffer_.find('\n');
    if (nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    }
    if (buffer_.size() > 4096) throw Error(name_ + ": a reply longer than 4096 bytes without a newline");
    const double left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) throw Error(name_ + ": no reply within " + std::to_string(timeout_s) + " s");
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, std::max(1, static_cast<int>(left * 1000)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;
    char buf[512];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n == 0) throw Error(name_ + ": the connection dropped (closed by the controller)");
    if (n < 0) {
      if (errno == EAGAIN || errno == EINTR) continue;
      throw Error(name_ + ": the connection dropped (" + errno_text() + ")");
    }
    buffer_.append(buf, static_cast<std::size_t>(n));
  }
}

TextProtocolActuators::TextProtocolActuators(const Setup& setup, const std::string& spec,
                                             const TextProtocolOptions& options)
    : Actuators(setup), options_(options), spec_(spec) {
  if (!(options.reply_timeout_s > 0) || !(options.connect_timeout_s > 0))
    throw InvalidInput("TextProtocolActuators: timeouts must be positive");
  channel_ = LineChannel::open(spec, options.connect_timeout_s);
  const std::string hello = transact("HELLO 1");
  if (hello.rfind("HELLO 1", 0) != 0) fail("HELLO 1", "expected 'HELLO 1 <name>', got '" + hello + "'");
  controller_ = hello.size() > 8 ? hello.substr(8) : "";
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
  if (reply.rfind("ERR", 0) == 0) throw Error(spec_ + ": the controller refused '" + command + "': " +
                                              (reply.size() > 4 ? reply.substr(4) : "(no reason given)"));
  return reply;
}

void TextProtocolActuators::move_steps(const std::string& joint, long long steps) {
  const Axis& a = axis(joint);
  check_command(a, status(joint).counted_steps, steps);
  if (steps == 0) return;
  const std::string cmd = "MOVE " + a.actuator.channel + " " + std::to_string(steps);
  const std::string reply = transact(cmd);
  if (reply != "OK") fail(cmd, "malformed reply '" + reply + "' (expected OK)");
}

void TextProtocolActuators::stop(const std::string& joint) {
  const std::string cmd = "STOP " + axis(joint).actuator.channel;
  const std::string reply = transact(cmd);
  if (reply != "OK") fail(cmd, "malformed reply '" + reply + "' (expected OK)");
}

void TextProtocolActuators::emergency_stop() {
  const std::string reply = transact("ESTOP");
  if (reply != "OK") fail("ESTOP", "malformed reply '" + reply + "' (expected OK)");
}

void TextProtocolActuators::reset() {
  const std::string reply = transact("RESET");
  if (reply != "OK") fail("RESET", "malformed reply '" + reply + "' (expected OK)");
}

AxisStatus TextProtocolActuators::status(const std::string& joint) {
  const std::string& channel = axis(joint).actuator.channel;
  const std::string cmd = "STATUS " + channel;
  const std::string reply = transact(cmd);
  std::istringstream in(reply);
  std::string word, ch, state;
  long long count = 0;
  if (!(in >> word >> ch >> state) || word != "STATUS" || ch != channel)
    fail(cmd, "malformed reply '" + reply + "' (expected 'STATUS " + channel + " <state> <steps>')");
  std::string count_text;
  if (!(in >> count_text) || count_text.find_first_not_of("-0123456789") != std::string::npos || count_text.empty() ||
      count_text.size() > 19)
    fail(cmd, "malformed reply '" + reply + "' (the step count is not a whole number)");
  count = std::stoll(count_text);
  AxisStatus s;
  if (state == "IDLE") s.state = MotionState::idle;
  else if (state == "MOVING") s.state = MotionState::moving;
  else if (state == "DONE") s.state = MotionState::done;
  else if (state == "FAULT") s.state = MotionState::fault;
  else fail(cmd, "malformed reply '" + reply + "' (unknown state '" + state + "')");
  s.counted_steps = count;
  std::getline(in >> std::ws, s.message);
  return s;
}

double TextProtocolActuators::now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

void TextProtocolActuators::wait_s(double seconds) {
  if (seconds > 0) std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}

}  // namespace semtwin::control
