// PhotoCache: decoded, undistorted photos shared by all planes, at the reductions they are asked
// for (1, 2, 4, 8: JPEG decodes directly at that size), evicted beyond a memory budget: the
// photo asked for again latest in a known schedule of the planes (Belady's rule), else the least
// recently used.
#pragma once

#include <cstdint>
#include <future>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <set>
#include <vector>

#include "twintex/scene/scene.h"

namespace twintex {

// `usable` (CV_8UC1, 255 = usable) at `size`, area-averaged: a reduced pixel is usable only
// where every pixel it averages is (COLMAP's mask convention).
cv::Mat ReducedUsableMask(const cv::Mat& usable, cv::Size size);

class PhotoCache {
 public:
  PhotoCache(const Scene& scene, size_t budget_bytes) : scene_(scene), budget_(budget_bytes) {}
  // Shared by every caller (and thread) asking for the same photo and reduction: `image` must
  // not be written, not even through a cv::Mat header copy (blur into a new Mat instead).
  struct Photo {
    cv::Mat image;  // 8-bit BGR, undistorted
    // CV_8UC1 of `image`'s size: 255 where every photo pixel under it may be used (the view's
    // mask, View::mask_path, reduced and undistorted like the photo), 0 elsewhere; empty when
    // the view has no mask (every pixel may be used).
    cv::Mat usable;
    Camera camera;  // pinhole camera of `image`
  };
  // Thread-safe. `reduction` in {1, 2, 4, 8}.
  std::shared_ptr<const Photo> Get(size_t view_index, int reduction);
  // Thread-safe, as of now: whether Get would return the photo at once (kCached), would wait
  // for another caller's decode of it (kBeingDecoded), or would decode it (kNotHeld).
  enum class Availability { kCached = 0, kNotHeld = 1, kBeingDecoded = 2 };
  Availability Available(size_t view_index, int reduction);
  size_t decodes() const { return decodes_; }
  size_t budget();  // thread-safe: the budget in bytes, as of now
  // Thread-safe, as of now: whether the budget holds every photo not in `excluded` at full size
  // (and its mask) at once; the order of the planes then does not decide what is decoded.
  bool HoldsEveryPhoto(const std::vector<bool>& excluded);
  // The planes' order, known ahead: `views_per_step[i]` are the views the i-th plane asks for.
  // Eviction then keeps the photos the planes under way and the next ones need. Which photos are
  // decoded changes, never their pixels.
  void SetSchedule(const std::vector<std::vector<size_t>>& views_per_step);
  // The plane at `step` of the schedule has started / finished (thread-safe). A finished plane
  // lets go of the photos that no plane under way or still to come asks for.
  void Started(size_t step);
  void Finished(size_t step);
  // Drops every cached photo (those in use stay alive with their users): pose refinement's
  // reduction is not the planes', so its photos would only hold memory through the plane stage.
  void Clear();
  // Thread-safe: a new budget, evicting what lies beyond it (photos in use stay alive with
  // their users).
  void SetBudget(size_t budget_bytes);

 private:
  // The photo read, reduced and undistorted (no lock held; throws InputError).
  std::shared_ptr<const Photo> Decode(size_t view_index, int reduction) const;
  using Key = std::pair<size_t, int>;
  void Evict(std::list<Key>::iterator entry);  // under mutex_
  void EvictBeyondBudget(size_t keep);         // under mutex_: the `keep` most recent always stay
  // Under mutex_: the first step at or after the oldest plane under way that asks for `view`
  // and has not had it yet; kTakenOnly: only planes under way that have had it (they may ask
  // again, to re-project a selected view); SIZE_MAX: none.
  static constexpr size_t kTakenOnly = SIZE_MAX - 1;
  size_t NextUse(size_t view) const;
  // Under mutex_: the oldest plane under way that asks for `view` and has not had it yet has now.
  void MarkTaken(size_t view);
  const Scene& scene_;
  size_t budget_, used_ = 0, decodes_ = 0;
  std::mutex mutex_;
  std::list<Key> lru_;
  std::map<Key, std::pair<std::shared_ptr<const Photo>, std::list<Key>::iterator>> entries_;
  std::map<Key, std::shared_future<std::shared_ptr<const Photo>>> decoding_;  // under way
  std::vector<std::vector<size_t>> steps_of_view_;                            // empty: no schedule
  std::set<size_t> under_way_;
  std::set<std::pair<size_t, size_t>> taken_;  // (step under way, view) it has had
  size_t next_start_ = 0;
};

}  // namespace twintex
