#include "twintex/planes/plane.h"

#include <gtest/gtest.h>

#include "test_util.h"
#include "twintex/core/triangulate.h"
#include "twintex/io/mesh_io.h"

namespace twintex {
namespace {

// Splits every polygon into triangles (what exporters often do to a modeler's proxy).
PolygonMesh Triangulated(const PolygonMesh& m) {
  PolygonMesh t;
  t.vertices = m.vertices;
  for (size_t f = 0; f < m.NumFaces(); ++f) {
    std::vector<Eigen::Vector3d> corners;
    for (uint32_t v : m.Face(f)) corners.push_back(m.vertices[v]);
    for (const auto& tri : TriangulatePolygon(corners)) {
      const uint32_t ids[3] = {m.Face(f)[tri[0]], m.Face(f)[tri[1]], m.Face(f)[tri[2]]};
      t.AddFace(ids);
    }
  }
  return t;
}

TEST(PlaneTest, WallWithAHoleIsOnePlaneWithTwoLoops) {
  const PolygonMesh m = test::WallWithWindow();
  const auto planes = SegmentPlanes(m, Eigen::Vector3d::UnitZ());
  ASSERT_EQ(planes.size(), 1u);
  const Plane& p = planes[0];
  EXPECT_NEAR(p.area, 60 - 4, 1e-9);
  ASSERT_EQ(p.loops.size(), 2u);
  EXPECT_EQ(p.loops[0].size(), 4u);
  EXPECT_EQ(p.loops[1].size(), 4u);
  EXPECT_LT((p.normal - Eigen::Vector3d(0, -1, 0)).norm(), 1e-9);
  EXPECT_LT((p.v - Eigen::Vector3d::UnitZ()).norm(), 1e-9);  // v up
  EXPECT_LT((p.u - Eigen::Vector3d::UnitX()).norm(), 1e-9);  // u to the right, seen from outside
  EXPECT_TRUE(p.Contains(p.ToPlane({1, 0, 1})));
  EXPECT_FALSE(p.Contains(p.ToPlane({5, 0, 3})));  // in the hole
}

TEST(PlaneTest, TriangulatedAndPolygonalProxiesGiveTheSamePlanes) {
  test::TempDir tmp;
  // A small synthetic building proxy: box with a pentagon gable end.
  PolygonMesh m;
  m.vertices = {{0, 0, 0}, {8, 0, 0}, {8, 6, 0}, {0, 6, 0}, {0, 0, 5},
                {8, 0, 5}, {8, 6, 5}, {0, 6, 5}, {8, 3, 7}, {0, 3, 7}};
  const std::vector<std::vector<uint32_t>> faces = {{0, 1, 5, 4},    {1, 2, 6, 8, 5}, {2, 3, 7, 6},
                                                    {3, 0, 4, 9, 7}, {4, 5, 8, 9},    {6, 7, 9, 8}};
  for (const auto& f : faces) m.AddFace(f);
  const auto poly = SegmentPlanes(m, Eigen::Vector3d::UnitZ());
  const auto tri = SegmentPlanes(Triangulated(m), Eigen::Vector3d::UnitZ());
  ASSERT_EQ(poly.size(), 6u);
  ASSERT_EQ(tri.size(), 6u);
  double a1 = 0, a2 = 0;
  for (const auto& p : poly) a1 += p.area;
  for (const auto& p : tri) a2 += p.area;
  EXPECT_NEAR(a1, a2, 1e-9);
  for (const auto& p : tri) {
    ASSERT_EQ(p.loops.size(), 1u);
    const bool gable = std::abs(std::abs(p.normal.x()) - 1) < 1e-9;
    EXPECT_EQ(p.loops[0].size(), gable ? 5u : 4u);  // collinear splits merged away
  }
}

TEST(PlaneTest, SharedDatasetsHaveTheirPlanarParts) {
  for (const auto& [name, parts] :
       {std::pair<const char*, size_t>{"castle-P19", 14}, {"herz-jesu-P8", 60}}) {
    const auto root = test::Dataset(name);
    if (root.empty()) GTEST_SKIP() << "../shared/datasets not present";
    const PolygonMesh m = ReadMesh(root / "proxy.ply");
    // Up is -z in these scenes.
    const auto planes = SegmentPlanes(m, -Eigen::Vector3d::UnitZ());
    EXPECT_EQ(planes.size(), parts) << name;
    for (const auto& p : planes) EXPECT_GT(p.area, 0) << name;
  }
}

}  // namespace
}  // namespace twintex

namespace twintex {
namespace {

// A wall whose every side is sampled by 50,000 collinear corners: the boundary merge keeps its 4
// corners (it erased from a vector, quadratic in the corners).
TEST(PlaneTest, FinelySampledBoundariesMergeToTheirCorners) {
  PolygonMesh m;
  std::vector<uint32_t> outer, window;
  const int k = 50000;
  auto side = [&](Eigen::Vector2d a, Eigen::Vector2d b) {
    for (int i = 0; i < k; ++i) {
      const Eigen::Vector2d q = a + (b - a) * double(i) / k;
      m.vertices.emplace_back(q.x(), 0, q.y());
      outer.push_back(static_cast<uint32_t>(m.vertices.size() - 1));
    }
  };
  side({0, 0}, {10, 0});
  side({10, 0}, {10, 6});
  side({10, 6}, {0, 6});
  side({0, 6}, {0, 0});
  m.AddFace(outer);
  const auto planes = SegmentPlanes(m, Eigen::Vector3d::UnitZ());
  ASSERT_EQ(planes.size(), 1u);
  EXPECT_EQ(planes[0].loops[0].size(), 4u);
  EXPECT_NEAR(planes[0].area, 60, 1e-6);
}

}  // namespace
}  // namespace twintex
