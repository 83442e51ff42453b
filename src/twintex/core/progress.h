// Logging verbosity and progress on stderr (stage, i/N, elapsed, ETA).
#pragma once

#include <chrono>
#include <mutex>
#include <string>

namespace twintex {

enum class Verbosity { kQuiet = 0, kNormal = 1, kVerbose = 2 };
void SetVerbosity(Verbosity v);
Verbosity GetVerbosity();

// Thread-safe progress of one stage: "[stage] i/N  elapsed 12s  ETA 30s". Prints at most a few
// times a second (and always the last step); silent with --quiet.
class Progress {
 public:
  Progress(std::string stage, size_t total, std::string unit = "");
  ~Progress();
  void Step(size_t n = 1);
  // At least `done` of the total are done (a count kept elsewhere, e.g. by all MPI ranks).
  void Reach(size_t done);
  void Finish();

 private:
  void Print(bool final_line);
  void PrintNowAndThen();  // under mutex_: at most every 250 ms, and the last step
  std::string stage_, unit_;
  size_t total_, done_ = 0;
  std::chrono::steady_clock::time_point start_, last_print_;
  std::mutex mutex_;
  bool finished_ = false;
  bool printed_ = false;
};

}  // namespace twintex
