#include "twintex/inpaint/unseen_plane.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "twintex/views/projected_image.h"

namespace twintex {
namespace {

// A rectangular plane w x h (scene units) with the given normal (frame axes u, v given).
Plane Rectangle(int id, double w, double h, const Eigen::Vector3d& normal, double area_scale = 1) {
  Plane p;
  p.id = id;
  p.normal = normal;
  p.u = normal.z() == 0 ? Eigen::Vector3d(-normal.y(), normal.x(), 0) : Eigen::Vector3d::UnitX();
  p.v = normal.cross(p.u);
  p.loops = {{{0, 0}, {w, 0}, {w, h}, {0, h}}};
  p.min = {0, 0}, p.max = {w, h};
  p.area = w * h * area_scale;
  return p;
}

TEST(UnseenPlaneTest, SiblingIsTheLargestPlaneOfTheSameOrientation) {
  const Plane wall_a = Rectangle(0, 10, 5, {1, 0, 0}), wall_b = Rectangle(1, 20, 5, {0, 1, 0});
  const Plane wall_c = Rectangle(2, 30, 5, {0.995, 0.0998, 0}),
              roof = Rectangle(3, 10, 10, {0, 0, 1});
  PlaneTexture t;
  const std::vector<const Plane*> planes = {&wall_a, &wall_b, &wall_c, &roof};
  const std::vector<const PlaneTexture*> textures = {&t, &t, &t, &t};
  EXPECT_EQ(SiblingTexture(Rectangle(9, 4, 4, {1, 0, 0}), planes, textures),
            2);  // wall_c: larger, within 6°
  EXPECT_EQ(SiblingTexture(Rectangle(9, 4, 4, {0, 0, -1}), planes, textures), 3);
  EXPECT_EQ(SiblingTexture(Rectangle(9, 4, 4, {0.7071, 0, 0.7071}), {&wall_b}, {&t}), -1);
}

// A textured wall (4 x 3 units at 0.02 per texel) with windows every `across` texels across and
// `up` up.
PlaneTexture WindowedWall(const Plane& sibling_plane, double texel = 0.02, int across = 40,
                          int up = 50) {
  PlaneTexture sibling;
  sibling.plane = 0;
  sibling.raster = MakePlaneRaster(sibling_plane, texel);
  sibling.region = PlaneRegion(sibling_plane, sibling.raster);
  sibling.image = cv::Mat(sibling.region.size(), CV_8UC3, cv::Scalar(150, 170, 190));
  for (int x = 10; x + 20 < sibling.image.cols; x += across)
    for (int y = 10; y + 30 < sibling.image.rows; y += up)
      cv::rectangle(sibling.image, cv::Rect(x, y, 20, 30), cv::Scalar(60, 50, 40), cv::FILLED);
  sibling.observed = sibling.region.clone();
  return sibling;
}

TEST(UnseenPlaneTest, TilesTheSiblingByWholePeriodsAndFillsEveryTexel) {
  const Plane sibling_plane = Rectangle(0, 4, 3, {0, 1, 0});
  const PlaneTexture sibling = WindowedWall(sibling_plane);
  const Plane target = Rectangle(5, 9, 2, {0, 1, 0});
  nlohmann::json report;
  const PlaneTexture t = SynthesizeUnseenPlane(target, sibling, 0, 4096, &report);
  EXPECT_EQ(t.plane, 5);
  EXPECT_EQ(t.image.cols, 450);
  EXPECT_EQ(cv::countNonZero(t.inpainted), cv::countNonZero(t.region));
  EXPECT_EQ(cv::countNonZero(t.observed), 0);
  EXPECT_EQ(report["period_texels"][0], 40);
  EXPECT_EQ(int(report["tile_texels"][0]) % 40, 0);
  // The tiling repeats whole periods: the texture is periodic with period 40 along u.
  EXPECT_EQ(cv::norm(t.image(cv::Rect(0, 0, 200, 100)), t.image(cv::Rect(200, 0, 200, 100)),
                     cv::NORM_INF),
            0);
  // Flat colour without a sibling.
  const PlaneTexture flat = FlatUnseenPlane(target, cv::Scalar(10, 20, 30), 0.05, 4096, &report);
  EXPECT_EQ(report["backend"], "mean colour");
  EXPECT_EQ(flat.image.at<cv::Vec3b>(10, 10), cv::Vec3b(10, 20, 30));
}

// A sibling larger than the structure inpainting's coarsest level is searched reduced (1/4
// here); the periods come out exact all the same: whole multiples of the windows' (the search
// takes none shorter than 1/15 of the longer side, 80 texels), which 4 does not divide.
TEST(UnseenPlaneTest, ALargeSiblingsPeriodsAreFoundExactly) {
  const Plane sibling_plane = Rectangle(0, 12, 8, {0, 1, 0});
  const PlaneTexture sibling = WindowedWall(sibling_plane, 0.01, 41, 53);  // 1200 x 800 texels
  const SiblingTile tile = MakeSiblingTile(sibling, 0.01, {1000, 700});
  ASSERT_GT(tile.period_x, 0);
  ASSERT_GT(tile.period_y, 0);
  EXPECT_EQ(tile.period_x % 41, 0) << tile.period_x;
  EXPECT_EQ(tile.period_y % 53, 0) << tile.period_y;
  EXPECT_EQ(tile.width % tile.period_x, 0);
  EXPECT_EQ(tile.height % tile.period_y, 0);
}

TEST(UnseenPlaneTest, APlaneWithinHalfTheSiblingCopiesItWithoutTheRepetitionSearch) {
  const Plane sibling_plane = Rectangle(0, 4, 3, {0, 1, 0});
  const PlaneTexture sibling = WindowedWall(sibling_plane);  // 200 x 150 texels
  const Plane target = Rectangle(5, 2, 1.5, {0, 1, 0});      // 100 x 75
  const SiblingTile unsearched = MakeSiblingTile(sibling, 0.02, {100, 75});
  const SiblingTile searched = MakeSiblingTile(sibling, 0.02, {101, 75});
  EXPECT_EQ(unsearched.period_x, 0);
  EXPECT_EQ(searched.period_x, 40);
  EXPECT_EQ(searched.width % 40, 0);
  nlohmann::json report;
  const PlaneTexture a = TileUnseenPlane(target, unsearched, 0.02, 0, 4096, &report);
  const PlaneTexture b = TileUnseenPlane(target, searched, 0.02, 0, 4096, &report);
  ASSERT_EQ(a.image.size(), cv::Size(100, 75));
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0);
  // ... and that is the sibling's bottom-left corner.
  const cv::Rect box = cv::boundingRect(sibling.region);
  EXPECT_EQ(
      cv::norm(a.image, sibling.image(cv::Rect(box.x, box.br().y - 75, 100, 75)), cv::NORM_INF), 0);
}

TEST(UnseenPlaneTest, ManyUnseenPlanesAtOnceAsOneByOne) {
  // Two walls of one orientation (one sibling, one tile), one of another orientation (flat),
  // and one so large that its texel is coarsened (another tile of the same sibling).
  const Plane wall = Rectangle(0, 4, 3, {0, 1, 0});
  const PlaneTexture texture = WindowedWall(wall);
  const std::vector<Plane> unseen = {Rectangle(5, 9, 2, {0, 1, 0}), Rectangle(6, 3, 7, {0, 1, 0}),
                                     Rectangle(7, 5, 5, {0, 0, 1}),
                                     Rectangle(8, 200, 2, {0, 1, 0})};
  std::vector<const Plane*> unseen_planes;
  for (const Plane& p : unseen) unseen_planes.push_back(&p);
  std::vector<nlohmann::json> reports;
  const std::vector<PlaneTexture> all =
      TextureUnseenPlanes(unseen_planes, {&wall}, {&texture}, 4096, &reports);
  ASSERT_EQ(all.size(), unseen.size());
  ASSERT_EQ(reports.size(), unseen.size());
  for (size_t k = 0; k < unseen.size(); ++k) {
    nlohmann::json report;
    const PlaneTexture one = TextureUnseenPlane(unseen[k], {&wall}, {&texture}, 4096, &report);
    EXPECT_EQ(reports[k], report) << k;
    EXPECT_EQ(all[k].plane, unseen[k].id);
    ASSERT_EQ(all[k].image.size(), one.image.size()) << k;
    EXPECT_EQ(cv::norm(all[k].image, one.image, cv::NORM_INF), 0) << k;
  }
  EXPECT_EQ(reports[0]["synthesized_from"], 0);
  EXPECT_EQ(reports[2]["backend"], "mean colour");
  EXPECT_GT(all[3].raster.texel, texture.raster.texel);
}

}  // namespace
}  // namespace twintex
