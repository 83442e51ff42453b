// ModelBuilder: assembles a TexturedModel from textured polygons, one texture per material.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "twintex/core/textured_model.h"

namespace twintex::synth {

class ModelBuilder {
 public:
  // Registers a texture; returns its material index.
  int AddMaterial(const cv::Mat& texture);
  // Adds a polygon (ordered corners, outward normal by the right-hand rule) with per-corner UVs
  // in [0,1] (OBJ convention: v up). Returns the face index.
  size_t AddPolygon(const std::vector<Eigen::Vector3d>& corners,
                    const std::vector<Eigen::Vector2d>& uvs, int material, int group = -1);
  // A planar quad a, b, c, d whose texture spans the rectangle [u0,u1]x[v0,v1] of its material.
  size_t AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                 const Eigen::Vector3d& d, int material, Eigen::Vector4d uv_rect = {0, 0, 1, 1},
                 int group = -1);
  // An axis-aligned-in-its-frame box: centre, half sizes along the columns of `axes`; every face
  // uses `material` in full. Returns the first face index.
  size_t AddBox(const Eigen::Vector3d& center, const Eigen::Vector3d& half,
                const Eigen::Matrix3d& axes, int material, int group = -1);
  int AddGroup(const std::string& name);

  // Appends all of `other` (its materials get new indices).
  void Append(const ModelBuilder& other);
  const TexturedModel& model() const { return model_; }
  TexturedModel& model() { return model_; }

 private:
  TexturedModel model_;
};

}  // namespace twintex::synth
