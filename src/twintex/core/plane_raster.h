// PlaneRaster: a texel grid on a plane in 3D (the rectified image of a proxy polygon).
#pragma once

#include <Eigen/Core>

namespace twintex {

// Texel (col, row) has its centre at corner + (col + 0.5) * texel * u - (row + 0.5) * texel * v
// (world or local coordinates, as the owner says). Row 0 is the top (v points up).
struct PlaneRaster {
  Eigen::Vector3d corner = Eigen::Vector3d::Zero(), u = Eigen::Vector3d::UnitX(),
                  v = Eigen::Vector3d::UnitY(), normal = Eigen::Vector3d::UnitZ();
  double texel = 0;
  int width = 0, height = 0;
  Eigen::Vector3d TexelCenter(int col, int row) const {
    return corner + (col + 0.5) * texel * u - (row + 0.5) * texel * v;
  }
  // Continuous texel coordinates (col, row; pixel (0,0) covers [0,1)^2) of a point on the plane.
  Eigen::Vector2d TexelOf(const Eigen::Vector3d& X) const {
    const Eigen::Vector3d d = X - corner;
    return {d.dot(u) / texel, -d.dot(v) / texel};
  }
};

}  // namespace twintex
