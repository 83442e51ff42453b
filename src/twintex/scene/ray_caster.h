// Ray casting against a mesh (Embree 3): visibility in the pipeline (occlusion by the proxy or
// a dense mesh) and the BVH under the renderer.
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "twintex/core/mesh.h"

namespace twintex {

struct RayCastHit {
  bool hit = false;
  float distance = std::numeric_limits<float>::infinity();
  uint32_t triangle = 0;  // index into RayCaster::triangles()
  float b1 = 0, b2 = 0;   // barycentrics of corners 1 and 2
};

class RayCaster {
 public:
  // One triangle of the triangulated mesh: its polygon and the polygon corners it uses.
  struct Triangle {
    int32_t face;
    std::array<uint32_t, 3> corner;  // indices into mesh.Face(face)
  };

  // `mesh` in the scene's local frame; polygons are triangulated (CGAL CDT).
  explicit RayCaster(const PolygonMesh& mesh);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  RayCastHit Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_min,
                       float t_max) const;
  // Distance to the first hit within (t_min, t_max), or +inf; `face` gets the polygon hit.
  float FirstHit(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_min,
                 float t_max, int32_t* face = nullptr) const;
  // Whether anything is hit within (t_min, t_max): FirstHit(...) < inf, found by Embree's
  // occlusion query, which stops at the first hit it meets instead of searching for the nearest.
  bool Occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_min,
                float t_max) const;
  // Occluded for rays from one origin: `occluded[i]` for directions[i] within
  // (t_min, t_max[i]), the rays traced together in Embree's stream mode (coherent rays).
  void Occluded(const Eigen::Vector3f& origin, std::span<const Eigen::Vector3f> directions,
                float t_min, std::span<const float> t_max, std::vector<uint8_t>* occluded) const;
  const std::vector<Triangle>& triangles() const { return triangles_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<Triangle> triangles_;
};

}  // namespace twintex
