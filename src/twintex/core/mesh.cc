#include "twintex/core/mesh.h"

#include <Eigen/Geometry>
#include <algorithm>

namespace twintex {

void PolygonMesh::AddFace(std::span<const uint32_t> vertex_ids, std::span<const uint32_t> uv,
                          int32_t group, int32_t material) {
  face_vertices.insert(face_vertices.end(), vertex_ids.begin(), vertex_ids.end());
  if (!uv.empty()) {
    face_texcoords.resize(face_offsets.back());  // earlier faces without UVs get index 0
    face_texcoords.insert(face_texcoords.end(), uv.begin(), uv.end());
  } else if (!face_texcoords.empty()) {
    face_texcoords.resize(face_vertices.size(), 0);
  }
  face_offsets.push_back(static_cast<uint32_t>(face_vertices.size()));
  if (group >= 0 || !face_group.empty()) {
    face_group.resize(NumFaces() - 1, -1);
    face_group.push_back(group);
  }
  if (material >= 0 || !face_material.empty()) {
    face_material.resize(NumFaces() - 1, -1);
    face_material.push_back(material);
  }
}

BoundingBox PolygonMesh::Bounds() const {
  BoundingBox box;
  for (const auto& v : vertices) box.Extend(v);
  return box;
}

Eigen::Vector3d PolygonMesh::FaceAreaNormal(size_t f) const {
  const auto face = Face(f);
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  const Eigen::Vector3d& o = vertices[face[0]];
  for (size_t i = 1; i + 1 < face.size(); ++i) {
    n += (vertices[face[i]] - o).cross(vertices[face[i + 1]] - o);
  }
  return 0.5 * n;
}

size_t PolygonMesh::NumTriangles() const {
  size_t n = 0;
  for (size_t f = 0; f < NumFaces(); ++f) n += FaceSize(f) >= 3 ? FaceSize(f) - 2 : 0;
  return n;
}

MeshCleanupReport RemoveDegenerateFaces(PolygonMesh* mesh, double relative_area_eps) {
  MeshCleanupReport report;
  const double diag = mesh->Bounds().Diagonal();
  const double min_area = relative_area_eps * diag * diag;
  PolygonMesh out;
  out.vertices = std::move(mesh->vertices);
  out.texcoords = std::move(mesh->texcoords);
  out.group_names = std::move(mesh->group_names);
  out.material_names = std::move(mesh->material_names);
  std::vector<uint32_t> ids, uvs;
  for (size_t f = 0; f < mesh->NumFaces(); ++f) {
    ids.clear();
    uvs.clear();
    const auto face = mesh->Face(f);
    for (size_t i = 0; i < face.size(); ++i) {
      if (!ids.empty() && ids.back() == face[i]) {
        ++report.repeated_corners;
        continue;
      }
      ids.push_back(face[i]);
      if (mesh->HasTexcoords()) uvs.push_back(mesh->FaceTexcoords(f)[i]);
    }
    while (ids.size() > 1 && ids.front() == ids.back()) {
      ids.pop_back();
      if (!uvs.empty()) uvs.pop_back();
      ++report.repeated_corners;
    }
    std::vector<uint32_t> sorted = ids;
    std::sort(sorted.begin(), sorted.end());
    const bool enough = std::unique(sorted.begin(), sorted.end()) - sorted.begin() >= 3;
    const int32_t group = mesh->face_group.empty() ? -1 : mesh->face_group[f];
    const int32_t material = mesh->face_material.empty() ? -1 : mesh->face_material[f];
    if (enough) {
      out.AddFace(ids, uvs, group, material);
      if (out.FaceAreaNormal(out.NumFaces() - 1).norm() > min_area) continue;
      // Zero area: undo.
      out.face_offsets.pop_back();
      out.face_vertices.resize(out.face_offsets.back());
      if (!out.face_texcoords.empty()) out.face_texcoords.resize(out.face_offsets.back());
      if (!out.face_group.empty()) out.face_group.pop_back();
      if (!out.face_material.empty()) out.face_material.pop_back();
    }
    ++report.degenerate_faces;
  }
  *mesh = std::move(out);
  return report;
}

}  // namespace twintex
