#pragma once
/// Errors of motif.
///
/// InputError: bad user input (malformed file, unknown name, wrong size, NaN). The message
/// names the thing and says what was expected. The command line maps it to exit status 2;
/// the service turns it into an "invalid input" reply and keeps serving.
#include <stdexcept>
#include <string>

namespace motif {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace motif
