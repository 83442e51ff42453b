#include "twintex/atlas/plane_texture_cache.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "test_util.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

CachedPlane MakePlane(int width, int height, bool inpainted) {
  CachedPlane p;
  p.texture.raster.width = width;
  p.texture.raster.height = height;
  p.texture.raster.texel = 0.05;
  p.texture.image = cv::Mat(height, width, CV_8UC3, cv::Scalar(10, 20, 30));
  p.texture.observed = cv::Mat(height, width, CV_8UC1, cv::Scalar(255));
  p.texture.region = cv::Mat(height, width, CV_8UC1, cv::Scalar(255));
  if (inpainted) p.texture.inpainted = cv::Mat(height, width, CV_8UC1, cv::Scalar(0));
  p.report = {{"id", 3}};
  return p;
}

TEST(PlaneTextureCacheTest, RoundTripAndKey) {
  test::TempDir work;
  WriteCachedPlane(work.path(), 3, "key-a", MakePlane(20, 10, true));
  const auto read = ReadCachedPlane(work.path(), 3, "key-a");
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->texture.image.size(), cv::Size(20, 10));
  EXPECT_EQ(read->texture.inpainted.size(), cv::Size(20, 10));
  EXPECT_EQ(read->report["id"], 3);
  EXPECT_FALSE(ReadCachedPlane(work.path(), 3, "key-b").has_value());
  EXPECT_FALSE(ReadCachedPlane(work.path(), 4, "key-a").has_value());
}

// An entry is replaced whole: a picture the new entry lacks (the inpainted mask, with
// inpainting switched off and another texel size) is gone, never read with the new entry.
TEST(PlaneTextureCacheTest, ARewrittenEntryKeepsNoPictureOfTheOldOne) {
  test::TempDir work;
  WriteCachedPlane(work.path(), 3, "old", MakePlane(20, 10, true));
  ASSERT_TRUE(fs::exists(work / "plane_0003_inpainted.png"));
  WriteCachedPlane(work.path(), 3, "new", MakePlane(40, 20, false));
  EXPECT_FALSE(fs::exists(work / "plane_0003_inpainted.png"));
  const auto read = ReadCachedPlane(work.path(), 3, "new");
  ASSERT_TRUE(read.has_value());
  EXPECT_TRUE(read->texture.inpainted.empty());
  EXPECT_EQ(read->texture.image.size(), cv::Size(40, 20));
}

// A picture replaced behind the entry's back (another size, or damaged) makes it no entry.
TEST(PlaneTextureCacheTest, AReplacedPictureInvalidatesTheEntry) {
  test::TempDir work;
  WriteCachedPlane(work.path(), 3, "k", MakePlane(20, 10, true));
  ASSERT_TRUE(cv::imwrite((work / "plane_0003_inpainted.png").string(),
                          cv::Mat(7, 9, CV_8UC1, cv::Scalar(255))));
  EXPECT_FALSE(ReadCachedPlane(work.path(), 3, "k").has_value());
  WriteCachedPlane(work.path(), 3, "k", MakePlane(20, 10, true));
  ASSERT_TRUE(ReadCachedPlane(work.path(), 3, "k").has_value());
  std::ofstream(work / "plane_0003_texture.png", std::ios::trunc) << "not a png";
  EXPECT_FALSE(ReadCachedPlane(work.path(), 3, "k").has_value());
}

}  // namespace
}  // namespace twintex
