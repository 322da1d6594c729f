// The text-protocol driver against a fake controller on 127.0.0.1 that speaks the protocol of
// docs/control.md, moves its axes in time and stops them on ESTOP or when the connection drops;
// told to, it answers nonsense, falls silent or hangs up.
#include "control/text_protocol.hpp"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "core/error.hpp"

namespace semtwin::control {
namespace {

const std::string kMotorised = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500_motorised.json";

class FakeController {
 public:
  enum class Misbehaviour { none, malformed_status, silent_move, drop_on_move };

  explicit FakeController(Misbehaviour m = Misbehaviour::none, double steps_per_s = 2000) : mode_(m), rate_(steps_per_s) {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // 127.0.0.1 only
    a.sin_port = 0;
    if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(listen_fd_, 1) != 0)
      throw std::runtime_error("fake controller: cannot listen on 127.0.0.1");
    socklen_t len = sizeof a;
    ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { serve(); });
  }
  ~FakeController() {
    stopping_ = true;
    ::shutdown(listen_fd_, SHUT_RDWR);
    ::close(listen_fd_);
    if (client_fd_ >= 0) ::shutdown(client_fd_, SHUT_RDWR);
    thread_.join();
  }
  std::string spec() const { return "tcp:127.0.0.1:" + std::to_string(port_); }
  // Steps made so far on a channel, and whether it still moves.
  long long position(const std::string& ch) {
    std::lock_guard<std::mutex> lock(mutex_);
    update();
    return axes_[ch].position;
  }
  bool moving(const std::string& ch) {
    std::lock_guard<std::mutex> lock(mutex_);
    update();
    return axes_[ch].remaining != 0;
  }
  bool estopped() const { return estopped_; }
  bool saw_disconnect() const { return disconnected_; }

 private:
  struct Axis {
    long long position = 0, remaining = 0;
    double last_s = 0;
  };
  double now() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
  void update() {  // steps made since the last look
    const double t = now();
    for (auto& [name, a] : axes_) {
      const long long can = static_cast<long long>((t - a.last_s) * rate_);
      if (can <= 0) continue;
      const long long n = std::min(can, std::llabs(a.remaining));
      a.position += a.remaining > 0 ? n : -n;
      a.remaining += a.remaining > 0 ? -n : n;
      a.last_s = t;
    }
  }
  void stop_all() {
    update();
    for (auto& [name, a] : axes_) a.remaining = 0;
  }
  void reply(const std::string& line) {
    const std::string out = line + "\n";
    ::send(client_fd_, out.data(), out.size(), MSG_NOSIGNAL);
  }
  void serve() {
    client_fd_ = ::accept(listen_fd_, nullptr, nullptr);
    if (client_fd_ < 0) return;
    std::string buffer;
    char buf[256];
    int statuses = 0;
    for (;;) {
      const ssize_t n = ::read(client_fd_, buf, sizeof buf);
      if (n <= 0) break;
      buffer.append(buf, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = buffer.find('\n')) != std::string::npos) {
        const std::string line = buffer.substr(0, nl);
        buffer.erase(0, nl + 1);
        std::istringstream in(line);
        std::string cmd, ch;
        in >> cmd >> ch;
        std::lock_guard<std::mutex> lock(mutex_);
        update();
        if (cmd == "HELLO") {
          reply("HELLO 1 fake-controller");
        } else if (cmd == "MOVE") {
          long long steps = 0;
          in >> steps;
          if (mode_ == Misbehaviour::silent_move || mode_ == Misbehaviour::drop_on_move) {
            axes_[ch].remaining += steps;  // takes it, then falls silent or the line goes
            axes_[ch].last_s = now();
            if (mode_ == Misbehaviour::drop_on_move) goto hang_up;
            continue;
          }
          if (estopped_) {
            reply("ERR emergency stop engaged");
            continue;
          }
          if (axes_[ch].remaining == 0) axes_[ch].last_s = now();
          axes_[ch].remaining += steps;
          reply("OK");
        } else if (cmd == "STOP") {
          axes_[ch].remaining = 0;
          reply("OK");
        } else if (cmd == "ESTOP") {
          stop_all();
          estopped_ = true;
          reply("OK");
        } else if (cmd == "RESET") {
          estopped_ = false;
          reply("OK");
        } else if (cmd == "STATUS") {
          if (mode_ == Misbehaviour::malformed_status && ++statuses > 2) {
            reply("STATUS " + ch + " WOBBLY twelve");
            continue;
          }
          const Axis& a = axes_[ch];
          reply("STATUS " + ch + " " + (a.remaining != 0 ? "MOVING" : estopped_ ? "IDLE" : "DONE") + " " +
                std::to_string(a.position) + (estopped_ ? " emergency stop" : ""));
        } else {
          reply("ERR unknown command '" + cmd + "'");
        }
      }
    }
  hang_up:
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_all();  // the protocol's rule: no connection, no motion
      disconnected_ = true;
    }
    ::shutdown(client_fd_, SHUT_RDWR);
    ::close(client_fd_);
    client_fd_ = -1;
  }

  Misbehaviour mode_;
  double rate_;
  int listen_fd_ = -1, port_ = 0;
  std::atomic<int> client_fd_{-1};
  std::thread thread_;
  std::mutex mutex_;
  std::map<std::string, Axis> axes_;
  std::atomic<bool> stopping_{false}, estopped_{false}, disconnected_{false};
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

TEST(TextProtocol, DrivesAFakeControllerOnLoopback) {
  const semtwin::Setup setup = load_setup(kMotorised);
  FakeController fake;
  TextProtocolActuators a(setup, fake.spec());
  EXPECT_EQ(a.controller_name(), "fake-controller");
  a.move_steps("stage.x", 200);  // channel X, 0.1 s at 2000 steps/s
  EXPECT_EQ(a.status("stage.x").state, MotionState::moving);
  a.move_to("stage.y", 12.5 + 0.05);  // 100 steps of 0.5 um on channel Y, waiting
  EXPECT_EQ(a.status("stage.y").counted_steps, 100);
  EXPECT_NEAR(a.counted_value("stage.y"), 12.55, 1e-9);
  while (a.any_moving()) a.wait_s(0.01);
  EXPECT_EQ(a.status("stage.x").counted_steps, 200);
  EXPECT_EQ(a.status("stage.x").state, MotionState::done);
  // Limits and the largest command are the set-up's, checked before anything is sent.
  EXPECT_THROW(a.move_steps("stage.x", 5000), InvalidInput);
  // A refusal is the controller's reason.
  a.move_steps("stage.z", 1000);
  a.emergency_stop();
  EXPECT_FALSE(fake.moving("Z"));
  EXPECT_TRUE(fake.estopped());
  try {
    a.move_steps("stage.z", 10);
    FAIL() << "a move during an emergency stop was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("emergency stop engaged"), std::string::npos) << e.what();
  }
  a.reset();
  EXPECT_NO_THROW(a.move_steps("stage.z", 10));
}

void expect_failure(FakeController::Misbehaviour mode, const std::string& expected) {
  const semtwin::Setup setup = load_setup(kMotorised);
  FakeController fake(mode);
  TextProtocolOptions o;
  o.reply_timeout_s = 0.2;
  TextProtocolActuators a(setup, fake.spec(), o);
  std::string message;
  try {
    a.move_steps("stage.x", 1000);  // 0.5 s of motion
    for (int k = 0; k < 100 && a.any_moving(); ++k) a.wait_s(0.01);
  } catch (const Error& e) {
    message = e.what();
  }
  EXPECT_NE(message.find(expected), std::string::npos) << message;
  EXPECT_NE(message.find("motion stopped"), std::string::npos) << message;
  EXPECT_NE(message.find(fake.spec()), std::string::npos) << message;
  EXPECT_EQ(a.failure(), message);
  // Stopped: by the driver's ESTOP, or by the controller when the connection went.
  for (int k = 0; k < 50 && !(fake.estopped() || fake.saw_disconnect()); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(fake.estopped() || fake.saw_disconnect());
  EXPECT_FALSE(fake.moving("X"));
  EXPECT_LT(fake.position("X"), 1000);
  // Every later command is refused with the same error.
  try {
    a.status("stage.x");
    FAIL() << "a failed driver answered";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(TextProtocol, MalformedReplyStopsTheMotion) {
  expect_failure(FakeController::Misbehaviour::malformed_status, "malformed reply 'STATUS X WOBBLY twelve'");
}

TEST(TextProtocol, TimeoutStopsTheMotion) {
  expect_failure(FakeController::Misbehaviour::silent_move, "no reply within");
}

TEST(TextProtocol, DroppedConnectionStopsTheMotion) {
  expect_failure(FakeController::Misbehaviour::drop_on_move, "the connection dropped");
}

TEST(TextProtocol, RefusesBadSpecsAndAbsentControllers) {
  const semtwin::Setup setup = load_setup(kMotorised);
  EXPECT_THROW(TextProtocolActuators(setup, "udp:1.2.3.4:5"), InvalidInput);
  EXPECT_THROW(TextProtocolActuators(setup, "tcp:127.0.0.1"), InvalidInput);
  EXPECT_THROW(TextProtocolActuators(setup, "serial:/dev/null:12345"), InvalidInput);
  try {
    TextProtocolActuators(setup, "serial:/dev/null");
    FAIL() << "/dev/null taken for a serial port";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a serial port"), std::string::npos) << e.what();
  }
  // A port nobody listens on (bound, never listening).
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  try {
    TextProtocolActuators(setup, "tcp:127.0.0.1:" + std::to_string(ntohs(a.sin_port)));
    FAIL() << "connected to nobody";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot connect"), std::string::npos) << e.what();
  }
  ::close(fd);
}

}  // namespace
}  // namespace semtwin::control
