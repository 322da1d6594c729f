#include "control/control_log.hpp"

#include <chrono>
#include <cstdio>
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
  if (!path.empty()) {
    file_.open(path, std::ios::out | std::ios::trunc);
    if (!file_) throw Error("control log: cannot write '" + path + "'");
    file_ << "wall_time\tclock_s\tkind\tjoint\tdetail\n";
    file_.flush();
  }
}

void ControlLog::write(double clock_s, const std::string& kind, const std::string& joint, const std::string& detail) {
  char clock[32];
  std::snprintf(clock, sizeof clock, "%.6f", clock_s);
  const std::string line = wall_time() + "\t" + clock + "\t" + kind + "\t" + (joint.empty() ? "-" : joint) + "\t" + detail;
  std::lock_guard<std::mutex> lock(mutex_);
  if (file_.is_open()) {
    file_ << line << '\n';
    file_.flush();  // a log that survives a crash or an emergency
  }
  recent_.push_back(line);
  while (recent_.size() > keep_) recent_.pop_front();
  ++written_;
}

std::vector<std::string> ControlLog::tail(std::size_t lines) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::size_t n = std::min(lines, recent_.size());
  return std::vector<std::string>(recent_.end() - static_cast<long>(n), recent_.end());
}

std::size_t ControlLog::lines_written() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return written_;
}

}  // namespace semtwin::control
