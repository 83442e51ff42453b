// Error types shared by every stage.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace twintex {

// Bad user input: a missing, empty, corrupt or inconsistent file. The CLI prints
// "twintex: error: PATH: MESSAGE" on one line and exits with code 2.
class InputError : public std::runtime_error {
 public:
  InputError(const std::filesystem::path& path, const std::string& message)
      : std::runtime_error(path.string() + ": " + message), path_(path), message_(message) {}
  const std::filesystem::path& path() const { return path_; }
  const std::string& message() const { return message_; }

 private:
  std::filesystem::path path_;
  std::string message_;
};

// Throws InputError unless `condition` holds.
inline void CheckInput(bool condition, const std::filesystem::path& path,
                       const std::string& message) {
  if (!condition) throw InputError(path, message);
}

}  // namespace twintex
