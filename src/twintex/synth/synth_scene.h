// `twintex synth`: synthetic scenes with ground truth (issue #3). Photos are rendered with the
// Embree renderer from the true geometry (buildings with recesses, balconies, porticos; trees,
// cars, lamp posts; a moving car), then given per-photo exposure and white balance, vignetting,
// sensor noise and JPEG compression. The written calibration can be perturbed (SfM error).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "twintex/core/textured_model.h"

namespace twintex::synth {

struct SynthOptions {
  std::string preset = "building";  // facade | building | block
  uint32_t seed = 1;
  int width = 2000, height = 1500;
  int views = 40;
  double pose_noise_deg = 0, pose_noise_dist = 0;  // std of the written calibration's error
  double focal_noise = 0;                          // relative std of the written focal length
  // The written proxy's error (metres along each plane's normal, degrees of tilt; std): a
  // modelled proxy is off by decimetres while the photos are calibrated well. gt/planes are
  // then the truth seen orthographically onto the written planes, not what a texture of the
  // proxy should show; held-out photos are the truth (docs/synthetic.md).
  double proxy_error = 0, proxy_tilt_deg = 0;
  // Camera placement: "mixed" (the preset's: orbits at several heights, walls, ground level) or
  // "ground" (every photo 1.5-2 m above the ground; building and block presets).
  std::string capture = "mixed";
  bool occluders = true;
  int buildings = 8;           // block preset
  double facade_texel = 0.02;  // metres per texel of true facades and gt plane textures
  int supersampling = 2;
  double holdout_fraction = 0.1;
  double exposure_range = 0.3;       // exposure gain in [1 - r, 1 + r]
  double white_balance_range = 0.1;  // per-channel gain in [1 - r, 1 + r]
  double vignetting = 0.25;          // brightness falls by this fraction at the image corners
  double noise_sigma = 1.5;          // Gaussian sensor noise, digital numbers
  int jpeg_quality = 95;

  // The preset's defaults (facade: 12 views 1600x1200; building: 40 views 2000x1500; block:
  // 150 views 3000x2000, 8 buildings).
  static SynthOptions ForPreset(const std::string& preset);
  std::string Check() const;
};

// Sky colour (BGR, 0..255) seen along a world direction (z up).
cv::Vec3f SkyColor(const Eigen::Vector3d& direction);

// Per-photo photometric effects as recorded in gt/photometric.json.
struct Photometric {
  double exposure = 1;
  cv::Vec3d white_balance{1, 1, 1};  // B, G, R gains
};
// photo = clamp(render * exposure * wb * (1 - vignetting * r^2)) with r = 1 at the corners
// (noise and JPEG not included).
cv::Mat ApplyPhotometric(const cv::Mat& render_bgr32, const Photometric& p, double vignetting);

// Generates the scene into `dir` (which must exist and be empty).
void WriteSynthScene(const SynthOptions& options, const std::filesystem::path& dir);

}  // namespace twintex::synth
