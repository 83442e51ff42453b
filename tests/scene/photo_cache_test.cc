#include "twintex/scene/photo_cache.h"

#include <gtest/gtest.h>

#include "test_util.h"
#include "twintex/scene/scene_loader.h"

namespace twintex {
namespace {

// Three planes asking for views {0, 1}, then {2, 0}, then {0}, with room for two photos.
size_t DecodesForThreePlanes(const Scene& scene, bool with_schedule) {
  const size_t photo_bytes = 64 * 48 * 3;
  PhotoCache photos(scene, 2 * photo_bytes + 1);
  const std::vector<std::vector<size_t>> steps = {{0, 1}, {2, 0}, {0}};
  if (with_schedule) photos.SetSchedule(steps);
  std::vector<cv::Mat> first_seen(scene.views.size());
  for (size_t step = 0; step < steps.size(); ++step) {
    photos.Started(step);
    for (size_t v : steps[step]) {
      const cv::Mat image = photos.Get(v, 1)->image;
      EXPECT_EQ(image.total() * image.elemSize(), photo_bytes);
      if (first_seen[v].empty())
        first_seen[v] = image.clone();
      else  // decoded again or kept: the same pixels
        EXPECT_EQ(cv::norm(image, first_seen[v], cv::NORM_INF), 0);
    }
    photos.Finished(step);
  }
  return photos.decodes();
}

TEST(PhotoCacheTest, AKnownScheduleKeepsThePhotoNeededNext) {
  test::TempDir tmp;
  test::WriteSmallBoxScene(tmp / "box", 3);
  const Scene scene = LoadScene(ResolveSceneFolder(tmp / "box"));
  ASSERT_EQ(scene.views.size(), 3u);
  // Least recently used evicts view 0 for view 2, and decodes it again for the second plane;
  // with the schedule, view 1 (never asked for again) goes instead.
  EXPECT_EQ(DecodesForThreePlanes(scene, false), 4u);
  EXPECT_EQ(DecodesForThreePlanes(scene, true), 3u);
}

}  // namespace
}  // namespace twintex
