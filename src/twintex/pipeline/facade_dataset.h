// A TwinTexSet-style training set for MMRP (paper §5.3): each photo projected onto each proxy
// plane it sees, the bounding box of what it sees cropped and tiled into square crops, and
// crops that are blurry, partly unseen, seen too obliquely, or dominated by vegetation or sky
// dropped (docs/inpainting.md states the heuristics).
#pragma once

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "twintex/scene/scene_loader.h"

namespace twintex {

struct FacadeDatasetOptions {
  int size = 512;               // crop side in texels (the photo's own resolution at most)
  double min_visible = 0.98;    // share of a crop's texels the photo sees unoccluded
  double min_sharpness = 30;    // variance of the Laplacian of the 8-bit grey crop
  double max_vegetation = 0.3;  // share of vegetation-like texels
  double max_sky = 0.3;         // share of sky-like texels
  double max_angle_deg = 60;    // between the plane's normal and the ray to the crop's centre
  std::string Check() const;
};

// What the filters see in a crop (8-bit BGR).
struct CropScores {
  double sharpness = 0;   // variance of the Laplacian
  double vegetation = 0;  // share: excess green 2G - R - B > 20 and G the largest channel
  double sky = 0;         // share: blue the largest channel by 10, bright (> 140), smooth
};
CropScores ScoreCrop(const cv::Mat& bgr);
// Why a crop is dropped ("blurry", "vegetation", "sky"), or "" when it is kept.
std::string RejectCrop(const CropScores& scores, const FacadeDatasetOptions& options);

struct FacadeSceneInput {
  std::string name;  // written in the manifest and used for file names
  SceneInput input;
  std::vector<std::string> excluded_views;  // never used (a holdout list)
};

// Writes the crops of every scene into `out` (PNG per crop, `scene/VIEW_pPLANE_N.png`) and
// returns the manifest: every crop with its provenance and scores, counts of dropped crops by
// reason. `progress` is called per plane (scene index, planes done, planes of that scene).
nlohmann::json BuildFacadeDataset(const std::vector<FacadeSceneInput>& scenes,
                                  const std::filesystem::path& out,
                                  const FacadeDatasetOptions& options,
                                  const std::function<void(size_t, size_t, size_t)>& progress = {});

}  // namespace twintex
