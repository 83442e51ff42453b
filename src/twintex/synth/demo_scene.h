// A small built-in scene with exact ground truth, made without any download: one box building
// with window-grid facades on a ground plane, photographed from an orbit. It exists so that
// `make demo` and the I/O tests have a real scene to read. The full generator with occluders,
// recesses and photometric effects is issue #3 (`twintex synth --preset facade|building|block`).
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

#include "twintex/scene/camera.h"
#include "twintex/scene/scene.h"

namespace twintex {

struct DemoSceneOptions {
  int width = 640;
  int height = 480;
  int num_views = 8;
  uint32_t seed = 1;
  // Camera model written to sparse/ and used to render the photos (distorted models render
  // distorted photos). `distortion` fills the model's distortion parameters in order.
  CameraModelId camera_model = CameraModelId::kPinhole;
  std::vector<double> distortion;
  Eigen::Vector3d world_offset = Eigen::Vector3d::Zero();  // e.g. (5e5, 5.4e6, 0) for UTM-like
  std::string Check() const;
};

// The scene in memory: cameras, views (names 0000.jpg ...), proxy mesh (world frame, origin 0).
Scene MakeDemoScene(const DemoSceneOptions& options);

// Renders the photo of view `index` of a scene made by MakeDemoScene (8-bit BGR).
cv::Mat RenderDemoPhoto(const Scene& scene, size_t index);

// Writes DIR/images/*.jpg, DIR/sparse/ (COLMAP text), DIR/cams/*.cam (pinhole cameras only),
// DIR/proxy.ply and DIR/scene.json.
void WriteDemoScene(const DemoSceneOptions& options, const std::filesystem::path& dir);

}  // namespace twintex
