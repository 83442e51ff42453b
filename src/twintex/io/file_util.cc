#include "twintex/io/file_util.h"

#include <fmt/format.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <thread>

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
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return std::tolower(c); });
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

namespace {

std::mutex& InterruptMutex() {
  static std::mutex m;
  return m;
}
std::set<fs::path>& TemporaryPaths() {
  static std::set<fs::path> paths;
  return paths;
}
std::string& InterruptNote() {
  static std::string note;
  return note;
}

// The path with symbolic links resolved as far as it exists, made absolute and normal.
fs::path Resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  if (ec) r = fs::absolute(p, ec).lexically_normal();
  // "a/b/" and "a/b" are the same place.
  if (!r.has_filename() && r.has_parent_path() && r != r.root_path()) r = r.parent_path();
  return r;
}

// Whether `inner` is `outer` or lies inside it (component-wise).
bool IsWithin(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin(), o = outer.begin();
  for (; o != outer.end(); ++o, ++i)
    if (i == inner.end() || *i != *o) return false;
  return true;
}

fs::path TemporarySibling(const fs::path& destination) {
  std::random_device rd;
  const fs::path abs = fs::absolute(destination);
  return abs.parent_path() /
         fmt::format(".{}.tmp-{}-{:08x}", abs.filename().string(), getpid(), rd());
}

}  // namespace

void WriteOutputMarker(const fs::path& dir, const char* name) {
  std::ofstream f(dir / name);
  f << "written by twintex: --overwrite may replace this folder, texture may resume from it\n";
  if (!f) throw InputError(dir / name, "cannot write file");
}

bool HasOutputMarker(const fs::path& dir, const char* name) {
  std::error_code ec;
  return fs::is_regular_file(dir / name, ec);
}

void CheckOutputLocation(const fs::path& out, std::span<const fs::path> inputs,
                         const std::string& option) {
  if (out.empty()) throw InputError(option, "empty path");
  const fs::path o = Resolved(out);
  for (const char* system : {"/proc", "/sys", "/dev"})
    if (IsWithin(o, system)) throw InputError(out, "not a place for output (a system folder)");
  for (const fs::path& input : inputs) {
    if (input.empty()) continue;
    const fs::path i = Resolved(input);
    if (IsWithin(o, i))
      throw InputError(out, fmt::format("{} is or lies inside the input {}; inputs are never "
                                        "written to (choose another {})",
                                        option, input.string(), option));
    if (IsWithin(i, o))
      throw InputError(out, fmt::format("{} contains the input {}; inputs are never written to "
                                        "(choose another {})",
                                        option, input.string(), option));
  }
  // A file on the way (FILE/sub) cannot become a folder.
  std::error_code ec;
  for (fs::path p = o.parent_path(); !p.empty() && p != p.root_path(); p = p.parent_path())
    if (fs::exists(p, ec)) {
      if (!fs::is_directory(p, ec)) throw InputError(out, p.string() + " is a file, not a folder");
      break;
    }
}

void WriteFileAtomically(const fs::path& path, std::string_view data) {
  std::error_code ec;
  if (path.empty()) throw InputError("--out", "empty path");
  if (fs::is_directory(path, ec)) throw InputError(path, "is a folder, expected a file name");
  const fs::path parent = fs::absolute(path).parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw InputError(parent, "cannot create folder: " + ec.message());
  const fs::path tmp = TemporarySibling(path);
  RegisterTemporaryPath(tmp);
  {
    std::ofstream f(tmp, std::ios::binary);
    if (f) f.write(data.data(), static_cast<std::streamsize>(data.size()));
    if (!f) {
      fs::remove(tmp, ec);
      UnregisterTemporaryPath(tmp);
      throw InputError(path, "cannot write file (permission denied or disk full?)");
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) fs::remove(tmp);
  UnregisterTemporaryPath(tmp);
  if (ec) throw InputError(path, "cannot write file: " + ec.message());
}

void RegisterTemporaryPath(const fs::path& path) {
  std::lock_guard lock(InterruptMutex());
  TemporaryPaths().insert(path);
}

void UnregisterTemporaryPath(const fs::path& path) {
  std::lock_guard lock(InterruptMutex());
  TemporaryPaths().erase(path);
}

void SetInterruptNote(const std::string& note) {
  std::lock_guard lock(InterruptMutex());
  InterruptNote() = note;
}

void InstallInterruptHandler() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  // A thread, not a signal handler: removing folders is not async-signal-safe.
  std::thread([signals] {
    int sig = 0;
    if (sigwait(&signals, &sig) != 0) return;
    std::lock_guard lock(InterruptMutex());
    std::error_code ec;
    for (const fs::path& p : TemporaryPaths()) fs::remove_all(p, ec);
    std::fprintf(stderr, "twintex: interrupted (%s)%s%s\n", strsignal(sig),
                 InterruptNote().empty() ? "" : "; ", InterruptNote().c_str());
    std::fflush(stderr);
    _exit(128 + sig);
  }).detach();
}

StagedOutputDir::StagedOutputDir(fs::path destination, bool overwrite, bool marker)
    : destination_(std::move(destination)), marker_(marker) {
  std::error_code ec;
  CheckOutputLocation(destination_, {});
  if (fs::exists(destination_, ec)) {
    if (!fs::is_directory(destination_, ec))
      throw InputError(destination_, "output exists and is a file, not a folder");
    if (!fs::is_empty(destination_, ec)) {
      if (!overwrite)
        throw InputError(destination_, "output already exists (pass --overwrite to replace it)");
      if (!HasOutputMarker(destination_))
        throw InputError(destination_,
                         fmt::format("folder is not empty and holds no twintex result (no {}); "
                                     "--overwrite replaces only earlier twintex output",
                                     kOutputMarker));
    }
  }
  const fs::path parent = fs::absolute(destination_).parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw InputError(parent, "cannot create folder: " + ec.message());
  staging_ = TemporarySibling(destination_);
  fs::create_directory(staging_, ec);
  if (ec) throw InputError(staging_, "cannot create folder: " + ec.message());
  RegisterTemporaryPath(staging_);
}

StagedOutputDir::~StagedOutputDir() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
  UnregisterTemporaryPath(staging_);
}

void StagedOutputDir::Commit() {
  std::error_code ec;
  if (marker_) WriteOutputMarker(staging_);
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
  UnregisterTemporaryPath(staging_);
  if (!backup.empty()) fs::remove_all(backup, ec);
}

}  // namespace twintex
