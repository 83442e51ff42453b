#include "fuzz_util.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>

namespace twintex::fuzz {
namespace fs = std::filesystem;

const fs::path& ScratchDir() {
  static const fs::path dir = [] {
    std::error_code ec;
    const fs::path root =
        fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
    fs::path d = root / ("twintex_fuzz_" + std::to_string(getpid()));
    fs::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(ScratchDir(), ec);
    });
    return d;
  }();
  return dir;
}

fs::path WriteScratch(const std::string& name, std::string_view data) {
  const fs::path p = ScratchDir() / name;
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(data.data(), static_cast<std::streamsize>(data.size()));
  return p;
}

std::vector<std::string_view> SplitParts(std::string_view data, size_t n) {
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < n) {
    const size_t at = data.find(kPartSeparator);
    if (at == std::string_view::npos) break;
    parts.push_back(data.substr(0, at));
    data.remove_prefix(at + kPartSeparator.size());
  }
  parts.push_back(data);
  parts.resize(n);
  return parts;
}

}  // namespace twintex::fuzz
