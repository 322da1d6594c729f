// Test helper: a scratch folder of this process's own under the system's temporary folder.
// Named after the caller's purpose and the process id, so that two runs of the same tests at once
// (two checkouts on one machine, a sanitizer build beside the normal one) never share, fill or
// delete each other's folder: with one fixed name, one run's clean-up removed the folder another
// run's LiveEngine was replaying from.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace semtwin {

inline std::filesystem::path scratch_dir(const std::string& name) {
  return std::filesystem::temp_directory_path() / (name + "_" + std::to_string(long(::getpid())));
}

}  // namespace semtwin
