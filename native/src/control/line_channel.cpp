#include "control/line_channel.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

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

}  // namespace semtwin::control
