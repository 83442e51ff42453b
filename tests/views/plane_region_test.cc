// PlaneRegion (the texels inside a plane's polygon) against the polygon test it accelerates.
#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"
#include "twintex/planes/plane.h"
#include "twintex/views/projected_image.h"

namespace twintex {
namespace {

void ExpectSameAsContains(const Plane& plane, double texel, int margin) {
  const PlaneRaster r = MakePlaneRaster(plane, texel, margin);
  const cv::Mat region = PlaneRegion(plane, r);
  size_t inside = 0;
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      const bool expected = plane.Contains(plane.ToPlane(r.TexelCenter(x, y)));
      ASSERT_EQ(region.at<uchar>(y, x) != 0, expected) << "texel " << x << ", " << y;
      inside += expected;
    }
  EXPECT_GT(inside, 0u);
}

// A wall with a window (two loops), texel centres exactly on the window's edges included.
TEST(PlaneRegionTest, WallWithAWindowMatchesContainsOnEveryTexel) {
  const PolygonMesh m = test::WallWithWindow();
  const auto planes = SegmentPlanes(m, Eigen::Vector3d::UnitZ());
  ASSERT_EQ(planes.size(), 1u);
  for (const double texel : {0.05, 0.5, 0.0371}) ExpectSameAsContains(planes[0], texel, 7);
}

// An ellipse of 20,000 corners, tilted: every texel as Plane::Contains says.
TEST(PlaneRegionTest, ManyCorneredPolygonMatchesContainsOnEveryTexel) {
  PolygonMesh m;
  std::vector<uint32_t> ids;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    m.vertices.emplace_back(5 * std::cos(t), 3 * std::sin(t), 0.4 * std::cos(t));
    ids.push_back(static_cast<uint32_t>(i));
  }
  m.AddFace(ids);
  const auto planes = SegmentPlanes(m, Eigen::Vector3d::UnitZ());
  ASSERT_EQ(planes.size(), 1u);
  EXPECT_GT(planes[0].loops[0].size(), 100u);
  ExpectSameAsContains(planes[0], 0.09, 3);
}

}  // namespace
}  // namespace twintex
