#include "twintex/lines/line_segment.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace twintex {

double AngleDeg(const LineSegment& l, const LineSegment& m) {
  const double c = std::min(1.0, std::abs(l.Direction().dot(m.Direction())));
  return std::acos(c) * 180 / M_PI;
}

double EndPointDistance(const LineSegment& l, const LineSegment& m) {
  return std::max(std::abs(m.SignedDistance(l.a)), std::abs(m.SignedDistance(l.b)));
}

double NonOverlap(const LineSegment& l, const LineSegment& m) {
  double w1 = m.Parameter(l.a), w2 = m.Parameter(l.b);
  if (w1 > w2) std::swap(w1, w2);
  if (w2 < 0 || w1 > 1) return std::numeric_limits<double>::infinity();  // cases 1, 2
  if (w1 >= 0 && w2 <= 1) return 0;                                      // case 3
  const double len = m.Length();                                         // case 4
  double n = std::numeric_limits<double>::infinity();
  if (w1 < 0) n = std::min(n, -w1 * len);
  if (w2 > 1) n = std::min(n, (w2 - 1) * len);
  return n;
}

bool Intersect(const LineSegment& l, const LineSegment& m, Eigen::Vector2d* point) {
  const Eigen::Vector2d d1 = l.b - l.a, d2 = m.b - m.a;
  const double den = d1.x() * d2.y() - d1.y() * d2.x();
  if (std::abs(den) < 1e-9 * d1.norm() * d2.norm()) return false;
  const Eigen::Vector2d w = m.a - l.a;
  const double t = (w.x() * d2.y() - w.y() * d2.x()) / den;
  *point = l.a + t * d1;
  return true;
}

}  // namespace twintex
