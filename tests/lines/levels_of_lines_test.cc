#include "twintex/lines/levels_of_lines.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace twintex {
namespace {

TEST(LineRelationsTest, NonOverlapHasThePapersFourCases) {
  const LineSegment b{{0, 0}, {100, 0}};
  EXPECT_TRUE(std::isinf(NonOverlap({{-50, 2}, {-10, 2}}, b)));  // case 1: before b
  EXPECT_TRUE(std::isinf(NonOverlap({{110, 2}, {150, 2}}, b)));  // case 2: after b
  EXPECT_DOUBLE_EQ(NonOverlap({{10, 2}, {90, 2}}, b), 0);        // case 3: inside
  EXPECT_NEAR(NonOverlap({{80, 2}, {130, 2}}, b), 30, 1e-9);     // case 4: overhangs by 30
  EXPECT_NEAR(NonOverlap({{-20, 2}, {140, 2}}, b), 20, 1e-9);  // case 4: covers b, smaller overhang
  EXPECT_NEAR(EndPointDistance({{0, 3}, {50, -4}}, b), 4, 1e-9);
  EXPECT_NEAR(AngleDeg({{0, 0}, {10, 10}}, b), 45, 1e-9);
  EXPECT_NEAR(AngleDeg({{10, 10}, {0, 0}}, b), 45, 1e-9);  // undirected
}

TEST(MergeLinesTest, JoinsCollinearPiecesAndKeepsParallelLinesApart) {
  const LineSet pieces = {{{0, 10}, {100, 10.5}},
                          {{115, 10.4}, {200, 10}},
                          {{210, 10.2}, {300, 10.1}},
                          {{0, 60}, {300, 60}},   // parallel, 50 px away: stays separate
                          {{400, 0}, {410, 0}}};  // short: dropped by min_length
  const LineSet lines = MergeLines(pieces, 0.95, 20, 20, 50);
  ASSERT_EQ(lines.size(), 2u);
  const LineSegment& merged =
      lines[0].Length() > 299 && std::abs(lines[0].a.y() - 10) < 2 ? lines[0] : lines[1];
  EXPECT_NEAR(std::min(merged.a.x(), merged.b.x()), 0, 0.5);
  EXPECT_NEAR(std::max(merged.a.x(), merged.b.x()), 300, 0.5);
  EXPECT_NEAR(merged.Midpoint().y(), 10.25, 0.3);
  // A gap larger than merge_gap keeps pieces apart.
  EXPECT_EQ(MergeLines({{{0, 0}, {100, 0}}, {{150, 0}, {250, 0}}}, 0.95, 20, 20, 0).size(), 2u);
}

TEST(MatchBoundaryTest, MatchesRefinesAndConnectsAlongASquare) {
  // B_i: a 200 x 200 square (counter-clockwise in image coordinates is irrelevant here).
  const std::vector<BoundaryEdge> boundary =
      BoundaryEdges({{{0, 0}, {200, 0}, {200, 200}, {0, 200}}});
  ASSERT_EQ(boundary.size(), 4u);
  const LineSet lines = {
      {{10, 3}, {90, 3}},       // edge 0, two pieces (ii merges them)
      {{100, 3.5}, {185, 3}},   //
      {{203, 15}, {203, 196}},  // edge 1
      // edge 2 (bottom) unseen: iv) connects edge 1's and edge 3's lines across it
      {{-2, 195}, {-2, 10}},     // edge 3
      {{50, -1}, {53, -1}},      // tiny, near edge 0: dropped (i)
      {{100, 100}, {150, 100}},  // interior line, matches nothing
  };
  const LoL1 lol1 = MatchBoundary(lines, boundary, 5, 10, 100);
  EXPECT_EQ(lol1.dropped_tiny, 1u);
  EXPECT_EQ(lol1.merged, 1u);
  EXPECT_EQ(lol1.connected, 1u);
  std::map<int, LineSegment> by_edge;
  int unmatched = 0;
  for (size_t i = 0; i < lol1.lines.size(); ++i)
    if (lol1.edge[i] >= 0)
      by_edge[lol1.edge[i]] = lol1.lines[i];
    else
      ++unmatched;
  EXPECT_EQ(unmatched, 1);
  ASSERT_EQ(by_edge.size(), 4u);
  // iii) neighbours share end points at their lines' intersections: (203, ~3) and (-2, ~3).
  EXPECT_LT((by_edge[0].b - by_edge[1].a).norm(), 1e-9);
  EXPECT_NEAR(by_edge[0].b.x(), 203, 0.1);
  EXPECT_NEAR(by_edge[0].b.y(), 3, 0.6);
  EXPECT_LT((by_edge[3].b - by_edge[0].a).norm(), 1e-9);
  EXPECT_LT((by_edge[1].b - by_edge[2].a).norm(), 1e-9);
  EXPECT_LT((by_edge[2].b - by_edge[3].a).norm(), 1e-9);
}

TEST(ClusterLinesTest, SeparatesFamiliesBySlopeAndDistance) {
  LineSet lines;
  // Three rows of horizontal lines (y = 100, 200, 300) and two columns of vertical ones.
  for (double y : {100.0, 200.0, 300.0})
    for (int k = 0; k < 4; ++k)
      lines.push_back({{20.0 + 100 * k, y + 0.5 * k}, {110.0 + 100 * k, y + 0.5 * k}});
  for (double x : {150.0, 350.0})
    for (int k = 0; k < 3; ++k)
      lines.push_back({{x + 0.3 * k, 20.0 + 120 * k}, {x + 0.3 * k, 130.0 + 120 * k}});
  const auto clusters = ClusterLines(lines, cv::Size(500, 400), 80, 0.1, 0.03);
  ASSERT_EQ(clusters.size(), 5u);
  for (const LineCluster& c : clusters) {
    // Members of one cluster share their family.
    const LineSegment& first = lines[c.members.front()];
    for (int m : c.members) {
      EXPECT_LT(AngleDeg(lines[m], first), 1);
      const bool horizontal = std::abs(first.Direction().x()) > 0.5;
      const Eigen::Vector2d d = lines[m].Midpoint() - first.Midpoint();
      EXPECT_LT(std::abs(horizontal ? d.y() : d.x()), 5);
    }
  }
}

}  // namespace
}  // namespace twintex
