// 2D polygon helpers shared by the stages.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace twintex {

// Even-odd point-in-polygon test (the loop's orientation does not matter).
inline bool PointInPolygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& q) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
    if ((poly[i].y() > q.y()) != (poly[j].y() > q.y()) &&
        q.x() < (poly[j].x() - poly[i].x()) * (q.y() - poly[i].y()) / (poly[j].y() - poly[i].y()) +
                    poly[i].x())
      inside = !inside;
  return inside;
}

}  // namespace twintex
