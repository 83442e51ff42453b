#include "twintex/io/file_util.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <random>

namespace twintex {
namespace fs = std::filesystem;

std::string ReadFileBytes(const fs::path& path, bool allow_empty) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "file not found");
  if (fs::is_directory(path, ec)) throw InputError(path, "is a folder, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file for reading");
  std::string data;
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size < 0) throw InputError(path, "cannot read file");
  data.resize(static_cast<size_t>(size));
  in.seekg(0);
  in.read(data.data(), size);
  if (!in) throw InputError(path, "read error");
  if (data.empty() && !allow_empty) throw InputError(path, "file is empty");
  return data;
}

void BinaryCursor::Need(size_t n) const {
  if (n > data_.size() - pos_)
    throw InputError(path_, fmt::format("truncated: needed {} more bytes at offset {} of {}", n,
                                        pos_, data_.size()));
}

std::string BinaryCursor::ReadCString() {
  const size_t end = data_.find('\0', pos_);
  if (end == std::string_view::npos)
    throw InputError(path_, fmt::format("truncated: unterminated string at offset {}", pos_));
  std::string s(data_.substr(pos_, end - pos_));
  pos_ = end + 1;
  return s;
}

std::vector<std::string_view> SplitWhitespace(std::string_view line) {
  std::vector<std::string_view> tokens;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) tokens.push_back(line.substr(i, j - i));
    i = j;
  }
  return tokens;
}

bool ParseDouble(std::string_view token, double* value) {
  if (token.empty()) return false;
  if (token.front() == '+') token.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), *value);
  if (ec == std::errc() && ptr == token.data() + token.size()) return true;
  // from_chars rejects out-of-range values; treat them as infinities so callers report them.
  if (ec == std::errc::result_out_of_range && ptr == token.data() + token.size()) {
    *value = token.front() == '-' ? -HUGE_VAL : HUGE_VAL;
    return true;
  }
  return false;
}

bool ParseInt64(std::string_view token, int64_t* value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), *value);
  return !token.empty() && ec == std::errc() && ptr == token.data() + token.size();
}

bool ParseUint64(std::string_view token, uint64_t* value) {
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), *value);
  return !token.empty() && ec == std::errc() && ptr == token.data() + token.size();
}

std::string ToLower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

fs::path FindCaseInsensitive(const fs::path& dir, std::string_view name) {
  std::error_code ec;
  if (fs::exists(dir / name, ec)) return dir / name;
  if (!fs::is_directory(dir, ec)) return {};
  const std::string wanted = ToLower(name);
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (ToLower(entry.path().filename().string()) == wanted) return entry.path();
  }
  return {};
}

StagedOutputDir::StagedOutputDir(fs::path destination, bool overwrite)
    : destination_(std::move(destination)) {
  std::error_code ec;
  if (fs::exists(destination_, ec)) {
    const bool empty_dir = fs::is_directory(destination_, ec) && fs::is_empty(destination_, ec);
    if (!empty_dir && !overwrite)
      throw InputError(destination_, "output already exists (pass --overwrite to replace it)");
  }
  const fs::path parent = fs::absolute(destination_).parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw InputError(parent, "cannot create folder: " + ec.message());
  std::random_device rd;
  staging_ = parent / fmt::format(".{}.tmp-{}-{:08x}", fs::absolute(destination_).filename().string(),
                                  getpid(), rd());
  fs::create_directory(staging_, ec);
  if (ec) throw InputError(staging_, "cannot create folder: " + ec.message());
}

StagedOutputDir::~StagedOutputDir() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagedOutputDir::Commit() {
  std::error_code ec;
  fs::path backup;
  if (fs::exists(destination_, ec)) {
    backup = staging_;
    backup += ".old";
    fs::rename(destination_, backup, ec);
    if (ec) throw InputError(destination_, "cannot replace existing output: " + ec.message());
  }
  fs::rename(staging_, destination_, ec);
  if (ec) {
    if (!backup.empty()) fs::rename(backup, destination_, ec);
    throw InputError(destination_, "cannot move output into place: " + ec.message());
  }
  committed_ = true;
  if (!backup.empty()) fs::remove_all(backup, ec);
}

}  // namespace twintex
