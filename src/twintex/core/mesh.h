// PolygonMesh: the proxy (and any other) mesh as polygons, n-gons kept whole.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace twintex {

struct BoundingBox {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  void Extend(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  bool Empty() const { return !(min.array() <= max.array()).all(); }
  Eigen::Vector3d Center() const { return 0.5 * (min + max); }
  double Diagonal() const { return Empty() ? 0.0 : (max - min).norm(); }
};

struct PolygonMesh {
  // Vertex positions, in the scene's local frame (see Scene::origin and docs/conventions.md).
  std::vector<Eigen::Vector3d> vertices;
  // Face f uses face_vertices[face_offsets[f] .. face_offsets[f + 1]).
  std::vector<uint32_t> face_offsets{0};
  std::vector<uint32_t> face_vertices;

  // Optional per-corner texture coordinates, parallel to face_vertices when non-empty.
  // OBJ convention: (0,0) is the bottom-left of the texture, v points up.
  std::vector<Eigen::Vector2d> texcoords;
  std::vector<uint32_t> face_texcoords;

  // Optional face groups (OBJ `g`/`o`) and materials (OBJ `usemtl`, one texture each).
  std::vector<int32_t> face_group;  // -1: none
  std::vector<std::string> group_names;
  std::vector<int32_t> face_material;  // -1: none
  std::vector<std::string> material_names;

  size_t NumFaces() const { return face_offsets.size() - 1; }
  size_t FaceSize(size_t f) const { return face_offsets[f + 1] - face_offsets[f]; }
  std::span<const uint32_t> Face(size_t f) const {
    return {face_vertices.data() + face_offsets[f], FaceSize(f)};
  }
  std::span<const uint32_t> FaceTexcoords(size_t f) const {
    return {face_texcoords.data() + face_offsets[f], FaceSize(f)};
  }
  bool HasTexcoords() const { return !face_texcoords.empty(); }

  // Appends a face; `uv` must be empty or as long as `vertex_ids`.
  void AddFace(std::span<const uint32_t> vertex_ids, std::span<const uint32_t> uv = {},
               int32_t group = -1, int32_t material = -1);

  BoundingBox Bounds() const;
  // Newell normal scaled by the polygon's area (zero for a degenerate face).
  Eigen::Vector3d FaceAreaNormal(size_t f) const;
  size_t NumTriangles() const;
};

// Result of cleaning a mesh read from a file.
struct MeshCleanupReport {
  size_t degenerate_faces = 0;  // fewer than 3 distinct corners, or zero area: skipped
  size_t repeated_corners = 0;  // consecutive duplicate corners removed
};

// Drops degenerate faces (fewer than 3 distinct corners, or area below
// `relative_area_eps` x bbox diagonal^2) and repeated consecutive corners.
MeshCleanupReport RemoveDegenerateFaces(PolygonMesh* mesh, double relative_area_eps = 1e-14);

}  // namespace twintex
