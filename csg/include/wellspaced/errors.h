/// @file errors.h
/// @brief The typed exceptions of wellspaced. Every message says what was expected and what came.
#pragma once

#include <stdexcept>
#include <string>

namespace wellspaced {

/// A scene file (or another input file) that cannot be used. what() is the full message:
/// "FILE: /json/path: expected ..., got ..." (or "FILE:LINE:COLUMN: ..." for syntax errors).
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

/// A request whose estimated size (points, voxels, memory) exceeds a configured limit; raised
/// before the work starts.
class LimitError : public std::runtime_error {
 public:
  explicit LimitError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace wellspaced
