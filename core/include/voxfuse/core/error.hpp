// One exception type for the library: the message names the file or parameter and what is wrong.
#pragma once

#include <stdexcept>
#include <string>

namespace voxfuse {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws voxfuse::Error with `message` unless `condition` holds; used to validate parameters.
inline void Require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

}  // namespace voxfuse
