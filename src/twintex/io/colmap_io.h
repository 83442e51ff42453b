// COLMAP sparse models: cameras, images and points3D, text (.txt) and binary (.bin).
#pragma once

#include <filesystem>

#include "twintex/scene/scene.h"

namespace twintex {

// Reads `dir`/{cameras,images,points3D}.txt into `scene` (cameras, views, points3d; world
// frame, scene->origin must be zero). points3D.txt may be absent. InputError on bad input.
void ReadColmapText(const std::filesystem::path& dir, Scene* scene);
void ReadColmapBinary(const std::filesystem::path& dir, Scene* scene);

// Writes the scene's calibration in world coordinates (the local origin is restored).
void WriteColmapText(const Scene& scene, const std::filesystem::path& dir);
void WriteColmapBinary(const Scene& scene, const std::filesystem::path& dir);

}  // namespace twintex
