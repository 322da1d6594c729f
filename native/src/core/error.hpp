// The two kinds of failure the core reports. The Python binding maps InvalidInput to ValueError and
// Error to semtwin.Error; messages name the input that was wrong and why.
#pragma once

#include <stdexcept>
#include <string>

namespace semtwin {

// The caller gave something unusable: a malformed file, a value out of range, an empty image.
class InvalidInput : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Valid input on which an operation could still not be carried out (e.g. a file that vanished).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace semtwin
