// Wall time per step of a task, for report.json (`seconds`): where a plane's time goes.
#pragma once

#include <chrono>
#include <functional>
#include <utility>

namespace twintex {

// Each Lap(step) hands `sink` the seconds since the previous lap (or since construction).
class StepClock {
 public:
  using Sink = std::function<void(const char* step, double seconds)>;
  explicit StepClock(Sink sink) : sink_(std::move(sink)) {}
  void Lap(const char* step) {
    const auto now = std::chrono::steady_clock::now();
    sink_(step, std::chrono::duration<double>(now - last_).count());
    last_ = now;
  }

 private:
  Sink sink_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace twintex
