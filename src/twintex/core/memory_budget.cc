#include "twintex/core/memory_budget.h"

#include <fmt/format.h>
#include <tbb/task.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <algorithm>

namespace twintex {

size_t MemoryBudget::PhysicalBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<size_t>(pages) * static_cast<size_t>(page) : 0;
}

size_t MemoryBudget::DefaultBytes() {
  constexpr size_t kGiB = size_t(1) << 30;
  const size_t physical = PhysicalBytes();
  if (physical == 0) return 2 * kGiB;
  return std::clamp(physical / 4, kGiB, 2 * kGiB);
}

std::string MemoryBudget::Describe() const {
  const double g = double(size_t(1) << 30);
  return fmt::format("{:.2f} GiB (photos {:.2f}, planes {:.2f})", total_bytes / g,
                     photo_bytes() / g, plane_bytes() / g);
}

std::shared_ptr<MemoryGate::Admission> MemoryGate::Admit(size_t bytes) {
  std::unique_lock lock(mutex_);
  // While an item runs on borrowed memory, nothing joins it.
  auto fits = [&] { return running_ == 0 || (lent_ == 0 && in_use_ + bytes <= limit_); };
  while (!fits()) {
#if __TBB_RESUMABLE_TASKS
    if (tbb::this_task_arena::current_thread_index() != tbb::task_arena::not_initialized) {
      // The callback runs on this thread once the task is suspended: it registers the resume
      // and lets go of the lock; Release resumes the task (maybe on another thread).
      tbb::task::suspend([&](tbb::task::suspend_point tag) {
        suspended_.push_back([tag] { tbb::task::resume(tag); });
        lock.unlock();
      });
      lock.lock();
      continue;
    }
#endif
    released_.wait(lock);
  }
  in_use_ += bytes;
  ++running_;
  peak_ = std::max(peak_, in_use_);
  if (in_use_ > limit_ && borrowable_ > 0) {
    lent_ = std::min(in_use_ - limit_, borrowable_);
    if (lend_) lend_(lent_);
  }
  return std::make_shared<Admission>(this, bytes);
}

void MemoryGate::Admission::ShrinkTo(size_t bytes) {
  if (bytes >= bytes_) return;
  gate_->Release(bytes_ - bytes, /*finished=*/false);
  bytes_ = bytes;
}

void MemoryGate::Release(size_t bytes, bool finished) {
  std::vector<std::function<void()>> resume;
  {
    std::lock_guard lock(mutex_);
    in_use_ -= bytes;
    if (finished) --running_;
    // What an item borrowed goes back when it is done or has shrunk into the limit.
    if (lent_ > 0 && (running_ == 0 || in_use_ <= limit_)) {
      lent_ = 0;
      if (lend_) lend_(0);
    }
    resume.swap(suspended_);
  }
  released_.notify_all();
  for (const auto& r : resume) r();  // each checks again whether it fits
}

}  // namespace twintex
