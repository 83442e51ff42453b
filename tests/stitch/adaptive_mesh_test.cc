#include "twintex/stitch/adaptive_mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

TEST(AdaptiveMeshTest, ConstraintsBecomeVertexChainsIncludingIntersections) {
  // Two crossing lines and one along the top; the crossing point splits both.
  const LineSet lines = {{{10, 50}, {190, 50}}, {{100, 10}, {100, 90}}, {{20, 5}, {180, 5}}};
  const AdaptiveMesh mesh = BuildAdaptiveMesh(lines, cv::Size(200, 100));
  ASSERT_EQ(mesh.line_vertices.size(), 3u);
  EXPECT_EQ(mesh.line_vertices[0].size(), 3u);  // a, crossing, b
  EXPECT_EQ(mesh.line_vertices[1].size(), 3u);
  EXPECT_EQ(mesh.line_vertices[2].size(), 2u);
  const Eigen::Vector2d crossing = mesh.vertices[mesh.line_vertices[0][1]];
  EXPECT_NEAR((crossing - Eigen::Vector2d(100, 50)).norm(), 0, 1e-9);
  // The triangles cover the image rectangle.
  double area = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector2d a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    const double s = 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
    EXPECT_GT(s, 0);
    area += s;
  }
  EXPECT_NEAR(area, 200 * 100, 1e-6);
}

TEST(AdaptiveMeshTest, AlignsMatchedLinesAndKeepsLinesStraight) {
  // A horizontal line at y = 40 must move onto y = 44 (Ea); a vertical line crossing it must
  // stay straight (El).
  const LineSet lines = {{{20, 40}, {180, 40}}, {{100, 10}, {100, 90}}, {{20, 80}, {180, 80}}};
  AdaptiveMesh mesh = BuildAdaptiveMesh(lines, cv::Size(200, 100));
  WarpOptions o;
  const WarpReport r = SolveWarp({{0, {{0, 44}, {200, 44}}}}, o, &mesh);
  EXPECT_GT(r.alignment_rms_before, 3.9);
  EXPECT_LT(r.alignment_rms_after, 1.0);  // Er and the smoothness term leave a small residual
  EXPECT_LT(r.energy_after, r.energy_before);
  EXPECT_EQ(r.foldovers_left, 0u);
  for (int v : mesh.line_vertices[0]) EXPECT_NEAR(mesh.Deformed(v).y(), 44, 1.0);
  // The vertical line's vertices stay on one line (x constant up to a small tolerance).
  const auto& chain = mesh.line_vertices[1];
  for (int v : chain) EXPECT_NEAR(mesh.Deformed(v).x(), mesh.Deformed(chain.front()).x(), 0.05);
  // Warping an image whose row 40 is marked moves the mark to row 44.
  cv::Mat img(100, 200, CV_8UC1, cv::Scalar(0));
  cv::line(img, cv::Point(0, 40), cv::Point(199, 40), cv::Scalar(255));
  const cv::Mat map = InverseWarpMap(mesh, img.size());
  cv::Mat shifted = map.clone();
  for (int y = 0; y < map.rows; ++y)
    for (int x = 0; x < map.cols; ++x) shifted.at<cv::Vec2f>(y, x) -= cv::Vec2f(0.5f, 0.5f);
  cv::Mat out;
  cv::remap(img, out, shifted, cv::noArray(), cv::INTER_LINEAR);
  int best_row = 0;
  double best = 0;
  for (int y = 0; y < out.rows; ++y) {
    const double s = cv::sum(out(cv::Rect(60, y, 80, 1)))[0];
    if (s > best) best = s, best_row = y;
  }
  EXPECT_NEAR(best_row, 44, 1);
}

TEST(AdaptiveMeshTest, ZeroOffsetsMapEveryPixelToItself) {
  const AdaptiveMesh mesh = BuildAdaptiveMesh({{{5, 5}, {60, 30}}}, cv::Size(64, 48));
  const cv::Mat map = InverseWarpMap(mesh, cv::Size(64, 48));
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      const cv::Vec2f q = map.at<cv::Vec2f>(y, x);
      ASSERT_NEAR(q[0], x + 0.5, 1e-4);
      ASSERT_NEAR(q[1], y + 0.5, 1e-4);
    }
}

TEST(AdaptiveMeshTest, ABandOfTheMapIsThoseRowsOfTheWholeMap) {
  const LineSet lines = {{{20, 40}, {180, 40}}, {{100, 10}, {100, 90}}};
  AdaptiveMesh mesh = BuildAdaptiveMesh(lines, cv::Size(200, 100));
  for (size_t v = 0; v < mesh.offsets.size(); ++v)
    mesh.offsets[v] = Eigen::Vector2d(0.3 * std::sin(0.7 * v), 2.5 * std::cos(1.3 * v));
  const cv::Mat whole = InverseWarpMap(mesh, cv::Size(200, 100));
  for (const cv::Range rows : {cv::Range(0, 37), cv::Range(37, 64), cv::Range(64, 100)}) {
    const cv::Mat band = InverseWarpMap(mesh, cv::Size(200, 100), rows);
    ASSERT_EQ(band.size(), cv::Size(200, rows.size()));
    EXPECT_EQ(cv::norm(band, whole.rowRange(rows), cv::NORM_INF), 0) << rows.start;
  }
}

// The map written row by row between the triangle's edges is the one every texel of the
// triangle's bounding box tested gives, to the bit, on a mesh of long thin triangles (many
// lines, nearly parallel, some nearly along the rows).
TEST(AdaptiveMeshTest, TheMapIsThatOfTestingEveryTexelOfEachTrianglesBox) {
  LineSet lines;
  for (int i = 0; i < 12; ++i)
    lines.push_back({{3.0 + 7 * i, 2.0 + 0.37 * i}, {250.0 - 3 * i, 9.0 + 8.1 * i + 0.01 * i * i}});
  for (int i = 0; i < 5; ++i) lines.push_back({{20.0 + 45 * i, 1.0}, {24.0 + 44 * i, 118.5}});
  lines.push_back({{0.5, 60.5}, {255.5, 60.5}});  // exactly along a row of texel centres
  const cv::Size size(256, 120);
  AdaptiveMesh mesh = BuildAdaptiveMesh(lines, size);
  for (size_t v = 0; v < mesh.offsets.size(); ++v)
    mesh.offsets[v] = Eigen::Vector2d(0.8 * std::sin(0.7 * v), 0.6 * std::cos(1.3 * v));
  const cv::Mat map = InverseWarpMap(mesh, size);
  cv::Mat brute(size, CV_32FC2, cv::Scalar(-1e6f, -1e6f));
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
    return 0.5 * ((b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x()));
  };
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector2d p0 = mesh.Deformed(t[0]), p1 = mesh.Deformed(t[1]),
                          p2 = mesh.Deformed(t[2]);
    const double area = cross(p0, p1, p2);
    if (std::abs(area) < 1e-9) continue;
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        const Eigen::Vector2d p(x + 0.5, y + 0.5);
        const double l1 = cross(p0, p, p2) / area, l2 = cross(p0, p1, p) / area, l0 = 1 - l1 - l2;
        if (l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9) continue;
        const Eigen::Vector2d q =
            l0 * mesh.vertices[t[0]] + l1 * mesh.vertices[t[1]] + l2 * mesh.vertices[t[2]];
        brute.at<cv::Vec2f>(y, x) = cv::Vec2f(static_cast<float>(q.x()), static_cast<float>(q.y()));
      }
  }
  EXPECT_GT(mesh.triangles.size(), 100u);
  EXPECT_EQ(cv::norm(map, brute, cv::NORM_INF), 0);
}

TEST(AdaptiveMeshTest, RepairsFoldOvers) {
  // Pulling one line across a neighbouring parallel one would fold the triangles between them.
  const LineSet lines = {{{20, 40}, {180, 40}}, {{20, 46}, {180, 46}}};
  AdaptiveMesh mesh = BuildAdaptiveMesh(lines, cv::Size(200, 100));
  WarpOptions o;
  o.lambda_smooth = 0;
  o.lambda_regular = 0.001;
  const WarpReport r = SolveWarp({{0, {{0, 60}, {200, 60}}}, {1, {{0, 46}, {200, 46}}}}, o, &mesh);
  EXPECT_GT(r.foldovers_found, 0u);
  EXPECT_EQ(r.foldovers_left, 0u);
}

}  // namespace
}  // namespace twintex
