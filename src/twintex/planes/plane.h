// Proxy polygons (paper §4, "Proxy polygon extraction"): the proxy mesh segmented into planar
// regions by region growing on face normals, each with its boundary B_i as ordered loops and a
// 2D frame for its texture.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "twintex/core/mesh.h"

namespace twintex {

struct PlaneOptions {
  double normal_cos = 0.975;       // planes.normal_cos (parameters.md): joins when cos >= this
  double distance_factor = 0.001;  // max vertex distance to the region's plane, x scene diagonal
  double collinear_deg = 0.5;      // boundary vertices whose turn is below this are merged
  std::string Check() const;
};

struct Plane {
  int id = 0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // least-squares plane n . x = offset
  double offset = 0;
  // 2D frame: X = origin + a * u + b * v, (u, v, normal) right-handed. u is horizontal (walls)
  // or along the longest boundary edge (roofs, ground); v points up.
  Eigen::Vector3d origin = Eigen::Vector3d::Zero(), u = Eigen::Vector3d::UnitX(),
                  v = Eigen::Vector3d::UnitY();
  std::vector<uint32_t> faces;  // proxy faces of this plane
  // Boundary B_i in frame coordinates: loops[0] the outer loop (counter-clockwise), then holes
  // (clockwise). Collinear vertices merged.
  std::vector<std::vector<Eigen::Vector2d>> loops;
  double area = 0;
  Eigen::Vector2d min = Eigen::Vector2d::Zero(), max = Eigen::Vector2d::Zero();  // loop bounds

  Eigen::Vector3d ToWorld(const Eigen::Vector2d& ab) const {
    return origin + ab.x() * u + ab.y() * v;
  }
  Eigen::Vector2d ToPlane(const Eigen::Vector3d& X) const {
    const Eigen::Vector3d d = X - origin;
    return {d.dot(u), d.dot(v)};
  }
  // Point-in-region test (outer loop minus holes), frame coordinates.
  bool Contains(const Eigen::Vector2d& ab) const;
};

// Segments `mesh` into planes. `up` is the scene's up direction (for the frames). Faces are
// grown from the largest; coplanar faces that do not touch stay separate planes.
std::vector<Plane> SegmentPlanes(const PolygonMesh& mesh, const Eigen::Vector3d& up,
                                 const PlaneOptions& options = {});

}  // namespace twintex
