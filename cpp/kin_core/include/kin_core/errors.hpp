// Errors raised at the kin_core boundary. Python sees them as kin_core.InputError
// (a ValueError) and kin_core.KinematicsError (a RuntimeError).
#pragma once

#include <stdexcept>
#include <string>

namespace kin_core {

/// Bad input from the caller: wrong sizes, NaN, out-of-range values, malformed descriptions.
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A failure inside a solver that is not the caller's fault.
class KinematicsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws InputError("<what>: expected <expected>, got <got>") when the sizes differ.
inline void require_size(const char* what, long expected, long got) {
  if (expected != got) {
    throw InputError(std::string(what) + ": expected " + std::to_string(expected) + ", got " +
                     std::to_string(got));
  }
}

}  // namespace kin_core
