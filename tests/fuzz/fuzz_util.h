// Shared by the libFuzzer targets: the input as files where a reader takes paths, and the rule
// every target enforces: a reader may accept its input or throw InputError, nothing else.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace twintex::fuzz {

// A private folder for this process (on /dev/shm where it exists), removed at exit.
const std::filesystem::path& ScratchDir();

// Writes `data` to ScratchDir()/name and returns the path.
std::filesystem::path WriteScratch(const std::string& name, std::string_view data);

// Splits a multi-file input at "\n--8<--\n" separators into exactly `n` parts (missing ones
// empty): the seed corpora of the COLMAP targets use it to hold cameras, images and points3D.
std::vector<std::string_view> SplitParts(std::string_view data, size_t n);
inline constexpr std::string_view kPartSeparator = "\n--8<--\n";

}  // namespace twintex::fuzz

// Runs `body` on the input; InputError is the expected rejection, anything else escapes to
// libFuzzer, which reports it as a crash.
#define TWINTEX_FUZZ_TARGET(body)                                            \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size) { \
    const std::string_view data(reinterpret_cast<const char*>(bytes), size); \
    try {                                                                    \
      body;                                                                  \
    } catch (const twintex::InputError&) {                                   \
    }                                                                        \
    return 0;                                                                \
  }
