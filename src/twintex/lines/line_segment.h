// Line segments in image (texel) coordinates and the paper's line-to-line relations (§5.1):
// θ (angle), D_l (end-point distance) and N (level of non-overlap with its four cases).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace twintex {

// Continuous coordinates: pixel (col, row) covers [col, col+1) x [row, row+1).
struct LineSegment {
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();
  double Length() const { return (b - a).norm(); }
  Eigen::Vector2d Direction() const { return (b - a).normalized(); }
  Eigen::Vector2d Normal() const {
    const Eigen::Vector2d d = Direction();
    return {-d.y(), d.x()};
  }
  Eigen::Vector2d Midpoint() const { return 0.5 * (a + b); }
  // Signed distance of p to the infinite line through the segment.
  double SignedDistance(const Eigen::Vector2d& p) const { return Normal().dot(p - a); }
  // Position of p's projection on the segment: 0 at a, 1 at b.
  double Parameter(const Eigen::Vector2d& p) const {
    return (p - a).dot(b - a) / (b - a).squaredNorm();
  }
  Eigen::Vector2d At(double w) const { return a + w * (b - a); }
};

// θ(L, M): angle between the undirected lines, degrees in [0, 90].
double AngleDeg(const LineSegment& l, const LineSegment& m);
// D_l(L, M): the larger distance of L's end points to M's line.
double EndPointDistance(const LineSegment& l, const LineSegment& m);
// N(L, M): L projected on M as L'. Cases 1 and 2 (L' entirely before or after M): infinity;
// case 3 (L' inside M): 0; case 4 (partial or covering): the smallest distance of an end point of
// L' outside M to M's end points.
double NonOverlap(const LineSegment& l, const LineSegment& m);
// Intersection of the two infinite lines; false when (nearly) parallel.
bool Intersect(const LineSegment& l, const LineSegment& m, Eigen::Vector2d* point);

using LineSet = std::vector<LineSegment>;

}  // namespace twintex
