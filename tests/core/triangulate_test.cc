#include "twintex/core/triangulate.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace twintex {
namespace {

double Area(const std::vector<Eigen::Vector3d>& p, const std::vector<std::array<uint32_t, 3>>& t,
            const Eigen::Vector3d& normal) {
  double a = 0;
  for (const auto& tri : t) {
    const double signed_area =
        0.5 * (p[tri[1]] - p[tri[0]]).cross(p[tri[2]] - p[tri[0]]).dot(normal);
    EXPECT_GT(signed_area, 0) << "triangle flipped";
    a += signed_area;
  }
  return a;
}

TEST(TriangulateTest, NonConvexLShapeInTiltedPlane) {
  // L-shape of area 3 in the xy plane, rotated into a tilted plane.
  std::vector<Eigen::Vector2d> l = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  std::vector<Eigen::Vector3d> p;
  for (const auto& q : l)
    p.push_back(R * Eigen::Vector3d(q.x(), q.y(), 0) + Eigen::Vector3d(5, 6, 7));
  const auto t = TriangulatePolygon(p);
  EXPECT_EQ(t.size(), 4u);
  EXPECT_NEAR(Area(p, t, R.col(2)), 3.0, 1e-12);
}

TEST(TriangulateTest, ClockwisePolygonKeepsItsOrientation) {
  std::vector<Eigen::Vector3d> p = {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}};  // normal -z
  const auto t = TriangulatePolygon(p);
  EXPECT_EQ(t.size(), 2u);
  EXPECT_NEAR(Area(p, t, -Eigen::Vector3d::UnitZ()), 1.0, 1e-12);
}

}  // namespace
}  // namespace twintex

namespace twintex {
namespace {

// A round roof of 200,000 corners (nearly co-circular: the worst case of one-by-one Delaunay
// insertion) and a star of 100,000 (non-convex): every triangle inside and oriented, the areas
// exact, in well under a second each (it took minutes for a million corners).
TEST(TriangulateTest, PolygonsWithManyCorners) {
  for (const bool star : {false, true}) {
    const size_t n = star ? 100000 : 200000;
    std::vector<Eigen::Vector3d> p(n);
    std::vector<Eigen::Vector2d> ring(n);
    for (size_t i = 0; i < n; ++i) {
      const double a = 2 * M_PI * double(i) / n, r = star && i % 2 ? 6.0 : 10.0;
      ring[i] = {r * std::cos(a), r * std::sin(a)};
      p[i] = {ring[i].x(), ring[i].y(), 3.0};
    }
    double area = 0;
    for (size_t i = 0; i < n; ++i)
      area += 0.5 * (ring[i].x() * ring[(i + 1) % n].y() - ring[(i + 1) % n].x() * ring[i].y());
    const auto t = TriangulatePolygon(p);
    EXPECT_EQ(t.size(), n - 2) << (star ? "star" : "round");
    EXPECT_NEAR(Area(p, t, Eigen::Vector3d::UnitZ()), area, 1e-9 * area);
  }
}

}  // namespace
}  // namespace twintex
