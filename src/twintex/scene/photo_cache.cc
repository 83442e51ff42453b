#include "twintex/scene/photo_cache.h"

#include <spdlog/spdlog.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <opencv2/imgproc.hpp>

#include "twintex/io/image_io.h"
#include "twintex/scene/undistort.h"

namespace twintex {

cv::Mat ReducedUsableMask(const cv::Mat& usable, cv::Size size) {
  if (usable.size() == size) return usable;
  cv::Mat reduced;
  cv::resize(usable, reduced, size, 0, 0, cv::INTER_AREA);
  return reduced == 255;
}

std::shared_ptr<const PhotoCache::Photo> PhotoCache::Decode(size_t view_index,
                                                            int reduction) const {
  const View& view = scene_.views[view_index];
  const Camera& camera = scene_.CameraOf(view);
  auto photo = std::make_shared<Photo>();
  const cv::Mat decoded = ReadImage(view.image_path, reduction);
  const Camera reduced = ReducedPinhole(camera, decoded.size());
  // The mask at the photo's reduction (COLMAP's convention: 0 = masked).
  cv::Mat usable;
  if (!view.mask_path.empty())
    usable = ReducedUsableMask(ReadGrayImage(view.mask_path) > 0, decoded.size());
  if (camera.IsPinhole()) {
    photo->image = decoded;
  } else {
    // Undistort at the reduced size: scale the distorted camera's pinhole part likewise.
    Camera scaled = camera;
    const double sx = static_cast<double>(decoded.cols) / camera.width,
                 sy = static_cast<double>(decoded.rows) / camera.height;
    scaled.width = decoded.cols;
    scaled.height = decoded.rows;
    const bool single = CameraModelParamNames(camera.model).substr(0, 2) == "f,";
    if (single) {
      scaled.params[0] *= sx;
      scaled.params[1] *= sx;
      scaled.params[2] *= sy;
    } else {
      scaled.params[0] *= sx;
      scaled.params[1] *= sy;
      scaled.params[2] *= sx;
      scaled.params[3] *= sy;
    }
    photo->image = UndistortImage(decoded, scaled);
    if (!usable.empty()) usable = UndistortImage(usable, scaled) == 255;
  }
  photo->usable = usable;
  photo->camera = reduced;
  return photo;
}

PhotoCache::Availability PhotoCache::Available(size_t view_index, int reduction) {
  const Key key{view_index, reduction};
  std::lock_guard<std::mutex> lock(mutex_);
  if (entries_.count(key)) return Availability::kCached;
  return decoding_.count(key) ? Availability::kBeingDecoded : Availability::kNotHeld;
}

std::shared_ptr<const PhotoCache::Photo> PhotoCache::Get(size_t view_index, int reduction) {
  const Key key{view_index, reduction};
  std::promise<std::shared_ptr<const Photo>> decoded;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    MarkTaken(view_index);
    auto it = entries_.find(key);
    if (it != entries_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second.second);
      return it->second.first;
    }
    // Being decoded for another plane: wait for that decode rather than make a second one (two
    // planes starting together asked for the same photos; castle-P19 decoded 4 of its 16 twice).
    // The decode is isolated (below): its thread runs only the decode's own parallel loops
    // meanwhile, never another plane's Get that could wait in turn, so this wait ends.
    if (auto pending = decoding_.find(key); pending != decoding_.end()) {
      const std::shared_future<std::shared_ptr<const Photo>> photo = pending->second;
      lock.unlock();
      return photo.get();  // or the decode's error
    }
    decoding_.emplace(key, decoded.get_future().share());
  }
  // Decode outside the lock (several photos decode in parallel).
  std::shared_ptr<const Photo> photo;
  try {
    tbb::this_task_arena::isolate([&] { photo = Decode(view_index, reduction); });
  } catch (...) {
    std::lock_guard<std::mutex> lock(mutex_);
    decoding_.erase(key);
    decoded.set_exception(std::current_exception());
    throw;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ++decodes_;
  spdlog::debug("photo cache: decoded {} at 1/{} ({} x {})", scene_.views[view_index].name,
                reduction, photo->image.cols, photo->image.rows);
  decoding_.erase(key);
  decoded.set_value(photo);
  lru_.push_front(key);
  entries_[key] = {photo, lru_.begin()};
  used_ += photo->image.total() * photo->image.elemSize() + photo->usable.total();
  EvictBeyondBudget(1);
  return photo;
}

size_t PhotoCache::budget() {
  std::lock_guard<std::mutex> lock(mutex_);
  return budget_;
}

bool PhotoCache::HoldsEveryPhoto(const std::vector<bool>& excluded) {
  size_t bytes = 0;
  for (size_t i = 0; i < scene_.views.size(); ++i) {
    const View& v = scene_.views[i];
    if ((i < excluded.size() && excluded[i]) || v.image_path.empty()) continue;
    const Camera& c = scene_.CameraOf(v);
    bytes += size_t(std::max(0, c.width)) * size_t(std::max(0, c.height)) *
             (v.mask_path.empty() ? 3 : 4);
  }
  return bytes <= budget();
}

void PhotoCache::SetBudget(size_t budget_bytes) {
  std::lock_guard<std::mutex> lock(mutex_);
  budget_ = budget_bytes;
  EvictBeyondBudget(0);
}

void PhotoCache::SetSchedule(const std::vector<std::vector<size_t>>& views_per_step) {
  std::lock_guard<std::mutex> lock(mutex_);
  steps_of_view_.assign(scene_.views.size(), {});
  for (size_t step = 0; step < views_per_step.size(); ++step)
    for (size_t v : views_per_step[step])
      if (v < steps_of_view_.size()) steps_of_view_[v].push_back(step);  // ascending
  under_way_.clear();
  taken_.clear();
  next_start_ = 0;
}

void PhotoCache::Started(size_t step) {
  std::lock_guard<std::mutex> lock(mutex_);
  under_way_.insert(step);
  next_start_ = std::max(next_start_, step + 1);
}

void PhotoCache::Finished(size_t step) {
  std::lock_guard<std::mutex> lock(mutex_);
  under_way_.erase(step);
  taken_.erase(taken_.lower_bound({step, 0}), taken_.lower_bound({step + 1, 0}));
  if (steps_of_view_.empty()) return;  // no schedule: no photo is known to be done with
  for (auto it = lru_.begin(); it != lru_.end();) {
    const auto entry = it++;
    if (NextUse(entry->first) == SIZE_MAX) Evict(entry);
  }
}

void PhotoCache::Clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  while (!lru_.empty()) Evict(lru_.begin());
}

void PhotoCache::Evict(std::list<Key>::iterator entry) {
  const Key old = *entry;
  lru_.erase(entry);
  const Photo& photo = *entries_[old].first;
  used_ -= photo.image.total() * photo.image.elemSize() + photo.usable.total();
  entries_.erase(old);
}

size_t PhotoCache::NextUse(size_t view) const {
  const size_t from = under_way_.empty() ? next_start_ : *under_way_.begin();
  if (view >= steps_of_view_.size()) return SIZE_MAX;
  const std::vector<size_t>& steps = steps_of_view_[view];
  auto it = std::lower_bound(steps.begin(), steps.end(), from);
  // A step before `next_start_` that is not under way is done: it asks for nothing more. One
  // under way that has had the photo asks for it again only to re-project a selected view.
  bool taken = false;
  for (; it != steps.end() && *it < next_start_; ++it) {
    if (!under_way_.count(*it)) continue;
    if (!taken_.count({*it, view})) break;
    taken = true;
  }
  if (it != steps.end()) return *it;
  return taken ? kTakenOnly : SIZE_MAX;
}

void PhotoCache::MarkTaken(size_t view) {
  if (view >= steps_of_view_.size()) return;
  for (size_t step : steps_of_view_[view])
    if (under_way_.count(step) && taken_.insert({step, view}).second) return;
}

void PhotoCache::EvictBeyondBudget(size_t keep) {
  while (used_ > budget_ && lru_.size() > keep) {
    // The least recently used, or with a schedule the one needed again latest (ties: the less
    // recently used); the `keep` most recent are not candidates.
    auto victim = std::prev(lru_.end());
    if (!steps_of_view_.empty()) {
      size_t latest = NextUse(victim->first);
      auto stop = lru_.begin();
      std::advance(stop, keep);
      for (auto it = victim; it != stop && latest != SIZE_MAX;) {
        --it;
        const size_t next = NextUse(it->first);
        if (next > latest) victim = it, latest = next;
      }
    }
    Evict(victim);
  }
}

}  // namespace twintex
