#include "twintex/core/progress.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>

namespace twintex {
namespace {
std::atomic<Verbosity> g_verbosity{Verbosity::kNormal};

std::string Duration(double s) {
  if (s < 60) return fmt::format("{:.0f}s", s);
  if (s < 3600) return fmt::format("{}m{:02d}s", int(s) / 60, int(s) % 60);
  return fmt::format("{}h{:02d}m", int(s) / 3600, (int(s) % 3600) / 60);
}
}  // namespace

void SetVerbosity(Verbosity v) {
  g_verbosity = v;
  spdlog::set_level(v == Verbosity::kQuiet     ? spdlog::level::warn
                    : v == Verbosity::kVerbose ? spdlog::level::debug
                                               : spdlog::level::info);
}
Verbosity GetVerbosity() { return g_verbosity; }

Progress::Progress(std::string stage, size_t total, std::string unit)
    : stage_(std::move(stage)),
      unit_(std::move(unit)),
      total_(total),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

Progress::~Progress() { Finish(); }

void Progress::Step(size_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += n;
  PrintNowAndThen();
}

void Progress::PrintNowAndThen() {
  const auto now = std::chrono::steady_clock::now();
  if (done_ >= total_ || now - last_print_ > std::chrono::milliseconds(250)) {
    last_print_ = now;
    Print(false);
  }
}

void Progress::Reach(size_t done) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (done <= done_) return;
  done_ = std::min(done, total_);
  PrintNowAndThen();
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (printed_ && isatty(STDERR_FILENO) && GetVerbosity() != Verbosity::kQuiet)
    std::fputc('\n', stderr);
}

void Progress::Print(bool) {
  if (GetVerbosity() == Verbosity::kQuiet) return;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::string line = fmt::format("[{}] {}/{}{}{}  elapsed {}", stage_, done_, total_,
                                 unit_.empty() ? "" : " ", unit_, Duration(elapsed));
  if (done_ > 0 && done_ < total_) line += "  ETA " + Duration(elapsed / done_ * (total_ - done_));
  // On a terminal the line is rewritten in place; in logs every update is its own line.
  if (isatty(STDERR_FILENO))
    std::fprintf(stderr, "\r%s\x1b[K", line.c_str());
  else
    std::fprintf(stderr, "%s\n", line.c_str());
  printed_ = true;
}

}  // namespace twintex
