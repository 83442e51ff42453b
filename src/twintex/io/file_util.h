// Small file helpers shared by the readers and writers: whole-file reads with clear errors,
// a binary cursor that reports truncation, number parsing, and staged output folders.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "twintex/core/error.h"

namespace twintex {

// Reads the whole file; InputError if it is missing, unreadable or (when `allow_empty` is
// false) empty.
std::string ReadFileBytes(const std::filesystem::path& path, bool allow_empty = false);

// Sequential reader over a byte buffer: every read past the end throws InputError "truncated".
class BinaryCursor {
 public:
  BinaryCursor(std::string_view data, std::filesystem::path path, bool big_endian = false)
      : data_(data), path_(std::move(path)), big_endian_(big_endian) {}
  template <typename T>
  T Read() {
    Need(sizeof(T));
    T value;
    std::memcpy(&value, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    if (big_endian_ != (std::endian::native == std::endian::big)) value = ByteSwap(value);
    return value;
  }
  // Null-terminated string.
  std::string ReadCString();
  void Skip(size_t n) {
    Need(n);
    pos_ += n;
  }
  size_t Position() const { return pos_; }
  size_t Remaining() const { return data_.size() - pos_; }
  const std::filesystem::path& path() const { return path_; }
  void Need(size_t n) const;

 private:
  template <typename T>
  static T ByteSwap(T value) {
    char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
    std::memcpy(&value, bytes, sizeof(T));
    return value;
  }
  std::string_view data_;
  std::filesystem::path path_;
  bool big_endian_;
  size_t pos_ = 0;
};

// Splits on blanks (spaces, tabs, CR).
std::vector<std::string_view> SplitWhitespace(std::string_view line);
// Strict number parsing: the whole token must be a number. NaN/inf are parsed (callers decide).
bool ParseDouble(std::string_view token, double* value);
bool ParseInt64(std::string_view token, int64_t* value);
bool ParseUint64(std::string_view token, uint64_t* value);

std::string ToLower(std::string_view s);
// Finds `name` in `dir` ignoring case (exact match preferred). Empty path if absent.
std::filesystem::path FindCaseInsensitive(const std::filesystem::path& dir, std::string_view name);

// The file twintex writes last into every output folder it completes. `--overwrite` replaces a
// folder only where it holds this marker, so a mistyped --out never deletes a user's data.
inline constexpr char kOutputMarker[] = ".twintex-output";
// Writes the marker file `name` (kOutputMarker by default) into `dir`; whether it is there.
void WriteOutputMarker(const std::filesystem::path& dir, const char* name = kOutputMarker);
bool HasOutputMarker(const std::filesystem::path& dir, const char* name = kOutputMarker);

// InputError (naming `option`) unless `out` is a usable output location: not empty, not inside
// /proc or /sys, and not equal to, inside, or above any of `inputs` (the scene folder, images,
// calibration, mesh, ...; empty entries are ignored). Symbolic links are resolved first.
void CheckOutputLocation(const std::filesystem::path& out,
                         std::span<const std::filesystem::path> inputs,
                         const std::string& option = "--out");

// Writes a file under a temporary name beside `path` and renames it into place: a failed or
// interrupted run leaves no partial file. InputError if `path` is a folder or its folder cannot be
// created or written.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view data);

// Temporary paths removed if the process is interrupted (SIGINT, SIGTERM, SIGHUP), and notes
// printed then (e.g. where resumable work was kept).
void RegisterTemporaryPath(const std::filesystem::path& path);
void UnregisterTemporaryPath(const std::filesystem::path& path);
void SetInterruptNote(const std::string& note);
// Blocks the termination signals in this thread (and the threads it starts later) and handles
// them on a watcher thread: registered temporary paths are removed, the note is printed, and the
// process exits with 128 + the signal number. Call first in main().
void InstallInterruptHandler();

// An output folder written under a temporary name and renamed into place by Commit(), so that a
// failed run leaves nothing at the destination. Without Commit() the temporary folder is removed.
class StagedOutputDir {
 public:
  // InputError if `destination` exists and is not an empty folder, unless `overwrite` and it
  // holds an earlier twintex result (kOutputMarker). With `marker`, Commit() writes the marker.
  StagedOutputDir(std::filesystem::path destination, bool overwrite, bool marker = true);
  ~StagedOutputDir();
  StagedOutputDir(const StagedOutputDir&) = delete;
  StagedOutputDir& operator=(const StagedOutputDir&) = delete;
  const std::filesystem::path& path() const { return staging_; }
  void Commit();

 private:
  std::filesystem::path destination_;
  std::filesystem::path staging_;
  bool marker_ = true;
  bool committed_ = false;
};

}  // namespace twintex
