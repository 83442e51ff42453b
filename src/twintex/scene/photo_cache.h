// PhotoCache: decoded, undistorted photos shared by all planes, at the reductions they are asked
// for (1, 2, 4, 8: JPEG decodes directly at that size), evicted least-recently-used beyond a
// memory budget.
#pragma once

#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>

#include "twintex/scene/scene.h"

namespace twintex {

class PhotoCache {
 public:
  PhotoCache(const Scene& scene, size_t budget_bytes) : scene_(scene), budget_(budget_bytes) {}
  // Shared by every caller (and thread) asking for the same photo and reduction: `image` must
  // not be written, not even through a cv::Mat header copy (blur into a new Mat instead).
  struct Photo {
    cv::Mat image;  // 8-bit BGR, undistorted
    Camera camera;  // pinhole camera of `image`
  };
  // Thread-safe. `reduction` in {1, 2, 4, 8}.
  std::shared_ptr<const Photo> Get(size_t view_index, int reduction);
  size_t decodes() const { return decodes_; }
  // Thread-safe: a new budget, evicting what lies beyond it (photos in use stay alive with
  // their users).
  void SetBudget(size_t budget_bytes);

 private:
  void EvictBeyondBudget(size_t keep);  // under mutex_: the `keep` most recent always stay
  const Scene& scene_;
  size_t budget_, used_ = 0, decodes_ = 0;
  std::mutex mutex_;
  using Key = std::pair<size_t, int>;
  std::list<Key> lru_;
  std::map<Key, std::pair<std::shared_ptr<const Photo>, std::list<Key>::iterator>> entries_;
};

}  // namespace twintex
