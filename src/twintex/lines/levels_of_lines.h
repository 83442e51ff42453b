// Levels of lines (paper §5.1): LoL0 (segments merged into global lines), LoL1 (lines matched to
// the proxy boundary B_i and refined by operations i-iv) and LoL2 (structural line clusters by
// dynamic K-means on slope and distance to the image centre).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "twintex/lines/line_detector.h"
#include "twintex/lines/line_segment.h"

namespace twintex {

// Pixel thresholds are the released values (parameters.md) for a texture whose longer side is
// `reference_size` texels; a smaller texture scales them down (never below 1.5 px).
struct LineOptions {
  LineDetector detector = LineDetector::kElsed;  // lines.detector: elsed | lsd
  ElsedOptions elsed;
  double reference_size = 4000;      // lines.reference_size
  double merge_cos = 0.95;           // lines.merge_cos
  double merge_distance = 20;        // lines.merge_distance (px)
  double merge_gap = 20;             // lines.merge_gap (px)
  double min_length = 300;           // lines.min_length (px): LoL0 keeps longer global lines
  double match_distance = 10;        // lines.match_distance: D_l (px)
  double match_angle_deg = 5;        // lines.match_angle_deg: θ
  double match_nonoverlap = 100;     // lines.match_nonoverlap: N (px)
  double cluster_min_length = 80;    // cluster.min_length (px): LoL1/LoL2 input lines
  double max_center_distance = 0.1;  // cluster.max_center_distance (normalised)
  double max_radius = 0.03;          // cluster.max_radius (normalised)
  std::string Check() const;
  // Pixels per released pixel for an image of this size.
  double Scale(const cv::Size& size) const;
};

// LoL0 merge: segments join a global line when |cos| >= merge_cos, their end points are within
// `distance` of it and the gap along it is at most `gap`. Returns lines of at least `min_length`.
LineSet MergeLines(const LineSet& segments, double merge_cos, double distance, double gap,
                   double min_length);

// A boundary edge b_m of B_i (texel coordinates) and its neighbours in its loop.
struct BoundaryEdge {
  LineSegment segment;
  int prev = -1, next = -1;  // neighbouring edges sharing segment.a / segment.b
};
std::vector<BoundaryEdge> BoundaryEdges(const std::vector<std::vector<Eigen::Vector2d>>& loops);

// LoL1: lines with the boundary edge each matches (-1: none), after refinements i-iv.
struct LoL1 {
  LineSet lines;
  std::vector<int> edge;  // per line: index into the boundary edges, or -1
  size_t matched_before_refinement = 0, dropped_tiny = 0, merged = 0, extended = 0, connected = 0;
};
// `lines`: candidate lines (merged, at least cluster_min_length long), thresholds in pixels.
LoL1 MatchBoundary(const LineSet& lines, const std::vector<BoundaryEdge>& boundary,
                   double angle_deg, double distance, double nonoverlap);

// LoL2: clusters of lines with similar slope and distance to the image centre.
struct LineCluster {
  double angle = 0;     // direction, radians in [0, π)
  double distance = 0;  // signed distance of the line to the image centre, over the diagonal
  std::vector<int> members;
  LineSegment representative;  // the longest member
};
std::vector<LineCluster> ClusterLines(const LineSet& lines, const cv::Size& size, double min_length,
                                      double max_center_distance, double max_radius);

// All levels of one image, thresholds already scaled.
struct LevelsOfLines {
  LineSet segments;  // detector output
  LineSet lol0;
  LoL1 lol1;
  std::vector<LineCluster> lol2;
};

}  // namespace twintex
