#include "twintex/scene/photo_cache.h"

#include "twintex/io/image_io.h"
#include "twintex/scene/undistort.h"

namespace twintex {

std::shared_ptr<const PhotoCache::Photo> PhotoCache::Get(size_t view_index, int reduction) {
  const Key key{view_index, reduction};
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(key);
    if (it != entries_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second.second);
      return it->second.first;
    }
  }
  // Decode outside the lock (several photos decode in parallel).
  const View& view = scene_.views[view_index];
  const Camera& camera = scene_.CameraOf(view);
  auto photo = std::make_shared<Photo>();
  const cv::Mat decoded = ReadImage(view.image_path, reduction);
  const Camera reduced = ReducedPinhole(camera, decoded.size());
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
  }
  photo->camera = reduced;
  std::lock_guard<std::mutex> lock(mutex_);
  ++decodes_;
  auto it = entries_.find(key);
  if (it != entries_.end()) return it->second.first;  // another thread was faster
  lru_.push_front(key);
  entries_[key] = {photo, lru_.begin()};
  used_ += photo->image.total() * photo->image.elemSize();
  EvictBeyondBudget(1);
  return photo;
}

void PhotoCache::SetBudget(size_t budget_bytes) {
  std::lock_guard<std::mutex> lock(mutex_);
  budget_ = budget_bytes;
  EvictBeyondBudget(0);
}

void PhotoCache::EvictBeyondBudget(size_t keep) {
  while (used_ > budget_ && lru_.size() > keep) {
    const Key old = lru_.back();
    lru_.pop_back();
    used_ -= entries_[old].first->image.total() * entries_[old].first->image.elemSize();
    entries_.erase(old);
  }
}

}  // namespace twintex
