// The calibration tests' shared helpers.
#pragma once

#include <functional>
#include <string>

#include "core/error.hpp"

namespace semtwin::calibration::test {

// What f refuses with (InvalidInput's message), or "(no error)".
inline std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace semtwin::calibration::test
