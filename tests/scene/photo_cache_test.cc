#include "twintex/scene/photo_cache.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <latch>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "test_util.h"
#include "twintex/core/error.h"
#include "twintex/scene/scene_loader.h"
#include "twintex/synth/demo_scene.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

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

// A plane under way asks for each photo once (again only to re-project a selected view): a
// photo it has had goes before one a later plane still needs, though both are the planes'
// under way.
TEST(PhotoCacheTest, APhotoThePlaneUnderWayHasHadGoesBeforeOneALaterPlaneNeeds) {
  test::TempDir tmp;
  test::WriteSmallBoxScene(tmp / "box", 3);
  const Scene scene = LoadScene(ResolveSceneFolder(tmp / "box"));
  PhotoCache photos(scene, 2 * 64 * 48 * 3 + 1);  // room for two photos
  photos.SetSchedule({{0, 1}, {2}, {0}});
  photos.Started(0);
  photos.Get(0, 1), photos.Get(1, 1);  // plane 0 goes on (stitching) with both had
  photos.Started(1);
  photos.Get(2, 1);  // view 1 goes: plane 2 asks for view 0
  photos.Finished(0);
  photos.Finished(1);
  photos.Started(2);
  photos.Get(0, 1);
  photos.Finished(2);
  EXPECT_EQ(photos.decodes(), 3u);
}

TEST(PhotoCacheTest, AFinishedPlaneLetsGoOfThePhotosNoLaterPlaneNeeds) {
  test::TempDir tmp;
  test::WriteSmallBoxScene(tmp / "box", 3);
  const Scene scene = LoadScene(ResolveSceneFolder(tmp / "box"));
  PhotoCache photos(scene, size_t(1) << 30);  // room for every photo: only the schedule evicts
  photos.SetSchedule({{0, 1}, {0, 2}});
  photos.Started(0);
  std::weak_ptr<const PhotoCache::Photo> view0 = photos.Get(0, 1), view1 = photos.Get(1, 1);
  photos.Started(1);
  std::weak_ptr<const PhotoCache::Photo> view2 = photos.Get(2, 1);
  photos.Finished(0);
  EXPECT_TRUE(view1.expired());  // no plane under way or to come asks for view 1
  EXPECT_FALSE(view0.expired());
  EXPECT_FALSE(view2.expired());
  photos.Finished(1);
  EXPECT_TRUE(view0.expired());
  EXPECT_TRUE(view2.expired());
  EXPECT_EQ(photos.decodes(), 3u);
}

TEST(PhotoCacheTest, ClearDropsEveryPhotoButThoseInUse) {
  test::TempDir tmp;
  test::WriteSmallBoxScene(tmp / "box", 3);
  const Scene scene = LoadScene(ResolveSceneFolder(tmp / "box"));
  PhotoCache photos(scene, size_t(1) << 30);
  const std::shared_ptr<const PhotoCache::Photo> held = photos.Get(0, 2);
  std::weak_ptr<const PhotoCache::Photo> dropped = photos.Get(1, 2);
  const cv::Mat pixels = held->image.clone();
  photos.Clear();
  EXPECT_TRUE(dropped.expired());
  EXPECT_EQ(cv::norm(held->image, pixels, cv::NORM_INF), 0);  // its user still has it
  photos.Get(0, 2);
  EXPECT_EQ(photos.decodes(), 3u);  // decoded again: the cache no longer held it
}

// Two photos of 1600 x 1200 with lens distortion: undistorted on decode, a decode of some
// length.
Scene WriteDistortedScene(const fs::path& dir) {
  DemoSceneOptions o;
  o.width = 1600;
  o.height = 1200;
  o.num_views = 2;
  o.camera_model = CameraModelId::kOpenCV;
  o.distortion = {-0.05, 0.01, 0, 0};
  WriteDemoScene(o, dir);
  return LoadScene(ResolveSceneFolder(dir));
}

TEST(PhotoCacheTest, AvailabilityFollowsTheDecode) {
  test::TempDir tmp;
  test::WriteSmallBoxScene(tmp / "box", 3);
  const Scene scene = LoadScene(ResolveSceneFolder(tmp / "box"));
  using A = PhotoCache::Availability;
  PhotoCache photos(scene, size_t(1) << 30);
  EXPECT_EQ(photos.Available(0, 1), A::kNotHeld);
  // While another thread decodes it: not held, then being decoded, then cached, never back.
  std::atomic<bool> done{false};
  std::thread asker([&] {
    photos.Get(0, 1);
    done = true;
  });
  std::vector<A> seen;
  while (!done) {
    const A now = photos.Available(0, 1);
    if (seen.empty() || seen.back() != now) seen.push_back(now);
    // Not a spin: the decode's thread takes the same lock to finish.
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  asker.join();
  const A last = photos.Available(0, 1);
  if (seen.empty() || seen.back() != last) seen.push_back(last);
  EXPECT_EQ(seen.back(), A::kCached);
  const std::vector<A> order = {A::kNotHeld, A::kBeingDecoded, A::kCached};
  for (size_t i = 1; i < seen.size(); ++i)
    EXPECT_LT(std::find(order.begin(), order.end(), seen[i - 1]),
              std::find(order.begin(), order.end(), seen[i]));
  EXPECT_EQ(photos.Available(0, 2), A::kNotHeld);  // another reduction is another photo
  EXPECT_EQ(photos.Available(1, 1), A::kNotHeld);
  photos.Clear();
  EXPECT_EQ(photos.Available(0, 1), A::kNotHeld);
  EXPECT_EQ(photos.decodes(), 1u);
}

// A photo's mask comes with it at every reduction; a reduced pixel is usable only where all
// the pixels it averages are.
TEST(PhotoCacheTest, MasksComeWithThePhotoAtItsReduction) {
  test::TempDir tmp;
  test::WriteSmallBoxScene(tmp / "box", 2);
  fs::create_directories(tmp / "masks");
  cv::Mat mask(48, 64, CV_8UC1, cv::Scalar(200));  // COLMAP: any value but 0 is usable
  mask(cv::Rect(17, 17, 8, 8)).setTo(0);
  ASSERT_TRUE(cv::imwrite((tmp / "masks" / "0000.jpg.png").string(), mask));
  SceneInput in = ResolveSceneFolder(tmp / "box");
  in.masks = tmp / "masks";
  const Scene scene = LoadScene(in);
  PhotoCache photos(scene, size_t(64) << 20);
  const auto full = photos.Get(0, 1);
  ASSERT_EQ(full->usable.size(), full->image.size());
  EXPECT_EQ(cv::countNonZero(full->usable == 0), 64);
  EXPECT_EQ(full->usable.at<uchar>(17, 17), 0);
  EXPECT_EQ(full->usable.at<uchar>(16, 16), 255);
  const auto half = photos.Get(0, 2);
  ASSERT_EQ(half->usable.size(), half->image.size());
  EXPECT_EQ(cv::countNonZero(half->usable == 0), 25);  // pixels 8..12: 16-17 to 24-25
  EXPECT_EQ(half->usable.at<uchar>(8, 8), 0);
  EXPECT_EQ(half->usable.at<uchar>(7, 7), 255);
  EXPECT_TRUE(photos.Get(1, 1)->usable.empty());  // no mask: every pixel usable
}

// `threads` threads asking for photo 0 at once; their photos.
std::vector<std::shared_ptr<const PhotoCache::Photo>> AskAtOnce(PhotoCache* photos, int threads) {
  std::vector<std::shared_ptr<const PhotoCache::Photo>> got(threads);
  std::latch start(threads);
  std::vector<std::thread> askers;
  for (int i = 0; i < threads; ++i)
    askers.emplace_back([&, i] {
      start.arrive_and_wait();
      try {
        got[i] = photos->Get(0, 1);
      } catch (const InputError&) {
      }
    });
  for (std::thread& t : askers) t.join();
  return got;
}

// Planes that start together ask for the same photos: one decode serves them all (here a
// distorted photo, undistorted by OpenCV's parallel loops while the others wait), and a decode
// that fails fails for each of them, and again when asked again.
TEST(PhotoCacheTest, ThreadsAskingAtOnceShareOneDecode) {
  test::TempDir tmp;
  const Scene scene = WriteDistortedScene(tmp / "box");
  {
    PhotoCache photos(scene, size_t(1) << 30);
    const auto got = AskAtOnce(&photos, 8);
    EXPECT_EQ(photos.decodes(), 1u);
    for (const auto& photo : got) {
      ASSERT_TRUE(photo);
      EXPECT_EQ(photo.get(), got[0].get());
    }
    EXPECT_EQ(got[0]->image.size(), cv::Size(1600, 1200));
  }
  // The photo corrupt: every asker gets the error, and none is left waiting.
  {
    std::ofstream(scene.views[0].image_path, std::ios::binary) << "not a JPEG";
    PhotoCache photos(scene, size_t(1) << 30);
    for (const auto& photo : AskAtOnce(&photos, 8)) EXPECT_FALSE(photo);
    EXPECT_THROW(photos.Get(0, 1), InputError);
    EXPECT_EQ(photos.decodes(), 0u);
  }
}

}  // namespace
}  // namespace twintex
