// Ray casting against a mesh (Embree 3) for visibility in the pipeline: occlusion by the proxy
// itself or by a dense occluder mesh.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "twintex/core/mesh.h"

namespace twintex {

class RayCaster {
 public:
  // `mesh` in the scene's local frame; polygons are triangulated.
  explicit RayCaster(const PolygonMesh& mesh);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;
  // Distance to the first hit along the ray within (t_min, t_max), or +inf. `face` gets the
  // mesh polygon hit when not null.
  float FirstHit(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_min,
                 float t_max, int32_t* face = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace twintex
