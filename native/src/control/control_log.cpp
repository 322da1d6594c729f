#include "control/control_log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "core/error.hpp"

namespace semtwin::control {

namespace {
std::string wall_time() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const long long us =
      std::chrono::duration_cast<std::chrono::microseconds>(now.time_since_epoch()).count() % 1000000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%06lldZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, us);
  return buf;
}
}  // namespace

ControlLog::ControlLog(const std::string& path, std::size_t keep_lines) : path_(path), keep_(keep_lines) {
  if (path.empty()) return;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error("control log: cannot write '" + path + "' (" + std::strerror(errno) + ")");
  if (!append_locked("wall_time\tclock_s\tkind\tjoint\tdetail")) throw Error(file_error_);  // the file is closed
}

ControlLog::~ControlLog() {
  if (fd_ >= 0) ::close(fd_);
}

bool ControlLog::append_locked(const std::string& line) {
  const std::string text = line + '\n';
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int why = n < 0 ? errno : ENOSPC;
      if (::ftruncate(fd_, file_bytes_) != 0) {
        // The part of the line stays; the reason below still says where the whole lines end.
      }
      ::close(fd_);
      fd_ = -1;
      file_error_ = "control log: writing '" + path_ + "' stopped after " + std::to_string(written_) + " lines (" +
                    std::strerror(why) + "); those lines are kept";
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  file_bytes_ += static_cast<long long>(text.size());
  return true;
}

void ControlLog::write(double clock_s, const std::string& kind, const std::string& joint, const std::string& detail) {
  char clock[32];
  std::snprintf(clock, sizeof clock, "%.6f", clock_s);
  const std::string line = wall_time() + "\t" + clock + "\t" + kind + "\t" + (joint.empty() ? "-" : joint) + "\t" + detail;
  std::lock_guard<std::mutex> lock(mutex_);
  if (fd_ >= 0 && !append_locked(line)) recent_.push_back(file_error_);  // the UI's tail says it too
  recent_.push_back(line);
  while (recent_.size() > keep_) recent_.pop_front();
  ++written_;
}

std::vector<std::string> ControlLog::tail(std::size_t lines) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::size_t n = std::min(lines, recent_.size());
  return std::vector<std::string>(recent_.end() - static_cast<long>(n), recent_.end());
}

std::string ControlLog::file_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return file_error_;
}

std::size_t ControlLog::lines_written() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return written_;
}

}  // namespace semtwin::control
