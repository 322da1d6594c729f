// Every command the controller sends and every measurement it takes, one line each, timestamped
// twice: the wall clock (UTC, ISO 8601, microseconds) and the actuators' clock (simulated or
// real seconds). Tab-separated: wall_time, clock_s, kind, joint ('-' for none), detail.
// The newest lines are also kept in memory for the UI.
// Each line reaches the file in whole writes as soon as it is made: a process killed at any
// moment leaves whole lines. A write that fails (a full disk) is cut back to the last whole line;
// the file then takes no more lines, file_error() says why, and the controller refuses new
// set-points (a station that cannot keep its record does not move).
#pragma once

#include <deque>
#include <mutex>
#include <string>
#include <vector>

namespace semtwin::control {

class ControlLog {
 public:
  // "" logs to memory only. Throws Error when the file cannot be opened for writing.
  explicit ControlLog(const std::string& path = "", std::size_t keep_lines = 200);
  ~ControlLog();
  ControlLog(const ControlLog&) = delete;
  ControlLog& operator=(const ControlLog&) = delete;
  void write(double clock_s, const std::string& kind, const std::string& joint, const std::string& detail);
  std::vector<std::string> tail(std::size_t lines) const;  // newest last
  const std::string& path() const { return path_; }
  std::size_t lines_written() const;
  // "" while every line has reached the file; else the path, the lines kept and the system's reason.
  std::string file_error() const;

 private:
  bool append_locked(const std::string& line);  // false (file_error_ set) when the write failed

  std::string path_;
  int fd_ = -1;
  long long file_bytes_ = 0;  // bytes of whole lines in the file
  std::string file_error_;
  std::size_t keep_;
  mutable std::mutex mutex_;
  std::deque<std::string> recent_;
  std::size_t written_ = 0;
};

}  // namespace semtwin::control
