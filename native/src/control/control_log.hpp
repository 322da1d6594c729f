// Every command the controller sends and every measurement it takes, one line each, timestamped
// twice: the wall clock (UTC, ISO 8601, microseconds) and the actuators' clock (simulated or
// real seconds). Tab-separated: wall_time, clock_s, kind, joint ('-' for none), detail.
// The newest lines are also kept in memory for the UI.
#pragma once

#include <deque>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

namespace semtwin::control {

class ControlLog {
 public:
  // "" logs to memory only. Throws Error when the file cannot be opened for writing.
  explicit ControlLog(const std::string& path = "", std::size_t keep_lines = 200);
  void write(double clock_s, const std::string& kind, const std::string& joint, const std::string& detail);
  std::vector<std::string> tail(std::size_t lines) const;  // newest last
  const std::string& path() const { return path_; }
  std::size_t lines_written() const;

 private:
  std::string path_;
  std::ofstream file_;
  std::size_t keep_;
  mutable std::mutex mutex_;
  std::deque<std::string> recent_;
  std::size_t written_ = 0;
};

}  // namespace semtwin::control
