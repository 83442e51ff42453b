// One memory budget for a run (`twintex texture --memory GB`): the photo cache's share, and a
// gate that lets planes run side by side only while their estimated working sets fit the
// planes' share. A plane larger than that share runs alone (and FindCandidates coarsens its
// texel to fit it).
#pragma once

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace twintex {

struct MemoryBudget {
  size_t total_bytes = 0;
  // How the budget is spent: decoded photos (PhotoCache), the planes in flight (candidates'
  // projections, stitching), and the rest (the scene, the occlusion structure, the finished
  // planes' textures kept for the atlas).
  static constexpr double kPhotoShare = 0.35, kPlaneShare = 0.45;
  size_t photo_bytes() const { return static_cast<size_t>(kPhotoShare * total_bytes); }
  size_t plane_bytes() const { return static_cast<size_t>(kPlaneShare * total_bytes); }
  size_t rest_bytes() const { return total_bytes - photo_bytes() - plane_bytes(); }
  // A plane larger than the planes' share runs alone and may borrow this much of the photos'
  // share meanwhile (the cache shrinks to the rest): on the synthetic block the default budget
  // coarsened five facades otherwise, and held-out SSIM fell by 0.012.
  static constexpr double kPhotoShareLent = 0.75;
  size_t borrowable_bytes() const { return static_cast<size_t>(kPhotoShareLent * photo_bytes()); }
  size_t largest_plane_bytes() const { return plane_bytes() + borrowable_bytes(); }
  // The default: a quarter of the machine's physical memory, at least 1 GiB and at most 2 GiB
  // (texturing is bound by photo decoding and per-plane work, not by a larger cache: a
  // 150-photo block takes about the same time with 8 GiB).
  static size_t DefaultBytes();
  static size_t PhysicalBytes();
  std::string Describe() const;  // "2.0 GiB (photos 0.7, planes 0.9)"
};

// Admits work whose estimated bytes fit beside what is already admitted; one item is always
// admitted when none is running, so a large one runs alone rather than never. An item larger
// than the limit may borrow up to `borrowable` bytes more from another share while it runs
// alone: `lend(bytes)` is told what is lent (0 when it is given back).
// Called from a oneTBB task, a waiting Admit suspends the task (tbb::task::suspend) instead of
// blocking its thread: the thread meanwhile works on the parallel loops of what was admitted.
// A blocked thread left a plane that runs alone one core short (on the synthetic block with
// the default budget, 1.31x the time of an unlimited budget).
class MemoryGate {
 public:
  explicit MemoryGate(size_t limit_bytes, size_t borrowable_bytes = 0,
                      std::function<void(size_t)> lend = {})
      : limit_(limit_bytes), borrowable_(borrowable_bytes), lend_(std::move(lend)) {}
  // What one admitted item holds; given back when destroyed.
  class Admission {
   public:
    Admission(MemoryGate* gate, size_t bytes) : gate_(gate), bytes_(bytes) {}
    ~Admission() { gate_->Release(bytes_, /*finished=*/true); }
    Admission(const Admission&) = delete;
    Admission& operator=(const Admission&) = delete;
    size_t bytes() const { return bytes_; }
    // The item's working set shrank to `bytes` (a plane past its stitching, or past its
    // candidates' projections): the rest is given back now, so that waiting items may start
    // while this one finishes, rather than when it is done.
    void ShrinkTo(size_t bytes);

   private:
    MemoryGate* gate_;
    size_t bytes_;
  };
  // Blocks until `bytes` fit.
  std::shared_ptr<Admission> Admit(size_t bytes);
  size_t limit() const { return limit_; }
  size_t largest_item() const { return limit_ + borrowable_; }  // what one item may use alone
  size_t peak_admitted() const { return peak_; }

 private:
  // Gives back `bytes`; `finished`: the item is done (else it goes on with less).
  void Release(size_t bytes, bool finished);
  size_t limit_, borrowable_, in_use_ = 0, running_ = 0, peak_ = 0, lent_ = 0;
  std::function<void(size_t)> lend_;
  std::mutex mutex_;
  std::condition_variable released_;              // waiters outside oneTBB tasks
  std::vector<std::function<void()>> suspended_;  // resumes the suspended waiters
};

}  // namespace twintex
