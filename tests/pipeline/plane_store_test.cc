#include "twintex/pipeline/plane_store.h"

#include <gtest/gtest.h>

#include "test_util.h"
#include "twintex/core/error.h"
#include "twintex/pipeline/assemble.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

CachedPlane SolidPlane(int width, int height, unsigned char value) {
  CachedPlane p;
  p.texture.raster.width = width;
  p.texture.raster.height = height;
  p.texture.raster.texel = 0.05;
  p.texture.image = cv::Mat(height, width, CV_8UC3, cv::Scalar::all(value));
  p.texture.observed = cv::Mat(height, width, CV_8UC1, cv::Scalar(255));
  p.texture.region = cv::Mat(height, width, CV_8UC1, cv::Scalar(255));
  p.report = {{"value", value}};
  return p;
}

TEST(PlaneStoreTest, KeyFollowsEveryInputTheOccluderMeshAndTheModel) {
  test::TempDir dir;
  test::WriteText(dir / "cameras.txt", "calibration");
  test::WriteText(dir / "proxy.obj", "v 0 0 0\n");
  test::WriteText(dir / "photo.jpg", "pixels");
  test::WriteText(dir / "dense.ply", "mesh");
  Scene scene;
  scene.cameras_path = dir / "cameras.txt";
  scene.mesh_path = dir / "proxy.obj";
  scene.views.resize(1);
  scene.views[0].image_path = dir / "photo.jpg";
  SceneInput input;
  const std::vector<bool> none = {false}, held_out = {true};
  const std::string key = PlaneStoreKey(scene, input, none, {});
  EXPECT_EQ(key.size(), 64u);  // SHA-256, hex
  EXPECT_EQ(key, PlaneStoreKey(scene, input, none, {}));
  EXPECT_NE(key, PlaneStoreKey(scene, input, held_out, {}));
  SceneInput with_occluders = input;
  with_occluders.occluder_mesh = dir / "dense.ply";
  const std::string occluded = PlaneStoreKey(scene, with_occluders, none, {});
  EXPECT_NE(key, occluded);
  test::WriteText(dir / "dense.ply", "another mesh");  // same path, other content
  EXPECT_NE(occluded, PlaneStoreKey(scene, with_occluders, none, {}));
  test::WriteText(dir / "config.yaml", "stitch:\n  enabled: false\n");
  EXPECT_NE(key, PlaneStoreKey(scene, input, none, dir / "config.yaml"));
  // A further input (the MMRP model of the inpainting), by content.
  test::WriteText(dir / "model.pt", "weights");
  const std::string with_model = PlaneStoreKey(scene, input, none, {}, {dir / "model.pt"});
  EXPECT_NE(key, with_model);
  test::WriteText(dir / "model.pt", "retrained weights");
  EXPECT_NE(with_model, PlaneStoreKey(scene, input, none, {}, {dir / "model.pt"}));
  test::WriteText(dir / "photo.jpg", "other pixels");
  EXPECT_NE(key, PlaneStoreKey(scene, input, none, {}));
}

TEST(PlaneStoreTest, ReadsOnlyItsOwnKeyAndMemoryCap) {
  test::TempDir dir;
  const PlaneStore store(dir / "work", "key-a"), other(dir / "work", "key-b");
  EXPECT_FALSE(PlaneStore::IsStore(store.dir()));
  store.Create();
  EXPECT_TRUE(PlaneStore::IsStore(store.dir()));
  EXPECT_EQ(store.Entries(), 0u);
  store.Write(1, SolidPlane(8, 4, 10));
  CachedPlane capped = SolidPlane(8, 4, 20);
  capped.report["texel_limited_by"] = "memory";
  capped.report["memory_cap_mb"] = 300;
  store.Write(2, capped);
  CachedPlane unstitched = SolidPlane(8, 4, 30);
  unstitched.report["stitch_skipped"] = "memory";
  unstitched.report["memory_cap_mb"] = 300;
  store.Write(4, unstitched);
  EXPECT_GT(store.Entries(), 0u);
  ASSERT_TRUE(store.Read(1, 4096).has_value());
  EXPECT_EQ(store.Read(1, 4096)->report["value"], 10);
  EXPECT_FALSE(other.Read(1, 4096).has_value());
  EXPECT_FALSE(store.Read(3, 4096).has_value());
  EXPECT_TRUE(store.Read(2, 300).has_value());
  EXPECT_FALSE(store.Read(2, 4096).has_value());  // coarsened under another cap
  EXPECT_TRUE(store.Read(4, 300).has_value());
  EXPECT_FALSE(store.Read(4, 4096).has_value());  // left unstitched under another cap
}

TEST(FinishedTexturesTest, WhatIsNotHeldComesBackFromTheStore) {
  test::TempDir dir;
  const PlaneStore store(dir / "work", "key");
  store.Create();
  const std::vector<int> ids = {7, 8, 9, 10};
  // 100 x 50 texels count 40000 bytes: a budget of 50000 holds one.
  FinishedTextures finished(ids.size(), 50000);
  for (size_t k = 0; k < 3; ++k) {
    CachedPlane p = SolidPlane(100, 50, static_cast<unsigned char>(10 * (k + 1)));
    store.Write(ids[k], p);
    finished.Put(k, std::move(p.texture));
  }
  finished.Put(3, PlaneTexture());  // no photo sees plane 10
  EXPECT_TRUE(finished.any_photo_textured());
  EXPECT_FALSE(finished.photo_textured(3));
  size_t read_back = 0;
  const std::vector<PlaneTexture> all = finished.TakeAll(store, ids, 4096, &read_back);
  EXPECT_EQ(read_back, 2u);
  ASSERT_EQ(all.size(), 4u);
  for (size_t k = 0; k < 3; ++k) {
    ASSERT_EQ(all[k].image.size(), cv::Size(100, 50)) << k;
    EXPECT_EQ(all[k].image.at<cv::Vec3b>(20, 30)[0], 10 * (k + 1)) << k;
  }
  EXPECT_TRUE(all[3].image.empty());
  // A texture not held whose entry went missing: an error naming the store.
  FinishedTextures lost(1, 0);
  lost.Put(0, SolidPlane(10, 10, 1).texture);
  EXPECT_THROW(lost.TakeAll(store, {42}, 4096, &read_back), InputError);
}

}  // namespace
}  // namespace twintex
