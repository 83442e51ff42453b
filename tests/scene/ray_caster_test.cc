// scene/ray_caster: the occlusion queries agree with the nearest-hit search.
#include "twintex/scene/ray_caster.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace twintex {
namespace {

// Two unit squares facing +z, one at z = 1 (x, y in [0, 1]) and one at z = 2 (shifted by 0.5 in
// x), and a triangle standing across them.
PolygonMesh Occluders() {
  PolygonMesh m;
  m.vertices = {{0, 0, 1},       {1, 0, 1},       {1, 1, 1},      {0, 1, 1},
                {0.5, 0, 2},     {1.5, 0, 2},     {1.5, 1, 2},    {0.5, 1, 2},
                {0.2, 0.5, 0.5}, {0.8, 0.5, 0.5}, {0.5, 0.5, 2.5}};
  const uint32_t a[] = {0, 1, 2, 3}, b[] = {4, 5, 6, 7}, c[] = {8, 9, 10};
  m.AddFace(a), m.AddFace(b), m.AddFace(c);
  return m;
}

TEST(RayCasterTest, OcclusionIsAHitBeforeTheEndOfTheRayAlone) {
  const RayCaster caster(Occluders());
  const Eigen::Vector3f origin(0.6f, 0.4f, -1.0f);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> target(-0.5f, 2.0f), depth(0.5f, 3.5f);
  std::vector<Eigen::Vector3f> directions;
  std::vector<float> reach;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector3f to(target(rng), target(rng), 1.5f);
    directions.push_back((to - origin).normalized());
    reach.push_back(depth(rng));
  }
  std::vector<uint8_t> batch;
  caster.Occluded(origin, directions, 0.0f, reach, &batch);
  ASSERT_EQ(batch.size(), directions.size());
  int hits = 0, misses = 0;
  for (size_t i = 0; i < directions.size(); ++i) {
    const bool nearest = std::isfinite(caster.FirstHit(origin, directions[i], 0.0f, reach[i]));
    EXPECT_EQ(caster.Occluded(origin, directions[i], 0.0f, reach[i]), nearest) << i;
    EXPECT_EQ(batch[i] != 0, nearest) << i;
    (nearest ? hits : misses) += 1;
  }
  // Both outcomes are exercised.
  EXPECT_GT(hits, 500);
  EXPECT_GT(misses, 500);
  // A ray that ends just before the first square is not occluded; one just past it is.
  const Eigen::Vector3f up(0, 0, 1), from(0.3f, 0.3f, 0.0f);
  EXPECT_FALSE(caster.Occluded(from, up, 0.0f, 0.99f));
  EXPECT_TRUE(caster.Occluded(from, up, 0.0f, 1.01f));
  caster.Occluded(from, std::vector<Eigen::Vector3f>{}, 0.0f, std::vector<float>{}, &batch);
  EXPECT_TRUE(batch.empty());
}

}  // namespace
}  // namespace twintex
