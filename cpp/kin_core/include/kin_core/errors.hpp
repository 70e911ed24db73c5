// The error raised at the kin_core boundary on bad input. Python sees it as
// kin_core.InputError, a ValueError. A solver that finds nothing says so in its result
// (IkResult::success, an empty optional); it does not throw.
#pragma once

#include <stdexcept>
#include <string>

namespace kin_core {

/// Bad input from the caller: wrong sizes, NaN, out-of-range values, malformed descriptions.
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Throws InputError("<what>: expected <expected>, got <got>") when the sizes differ.
inline void require_size(const char* what, long expected, long got) {
  if (expected != got) {
    throw InputError(std::string(what) + ": expected " + std::to_string(expected) + ", got " +
                     std::to_string(got));
  }
}

}  // namespace kin_core
