// TexturedModel: the output of the pipeline, a polygon mesh with UVs and texture atlases.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "twintex/core/mesh.h"

namespace twintex {

struct TexturedModel {
  // Vertices in the local frame, faces with per-corner texcoords (OBJ convention, v up) and
  // face_material indexing `atlases`.
  PolygonMesh mesh;
  std::vector<cv::Mat> atlases;  // 8-bit BGR, one per material
  // Per atlas page, the selection order of the view behind each texel (PlaneTexture::
  // selection_rank, same layout as `atlases`); empty when no plane knew it.
  std::vector<cv::Mat> selection_atlases;
  // Per face of `mesh`, the id of its proxy plane (-1: none); the GLB carries it as _PLANE.
  std::vector<int32_t> face_plane;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // X_world = X_local + origin
  // The scene's up (unit length; zero: unknown). The GLB's root node turns it into glTF's +y.
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
};

}  // namespace twintex
