// A held-out check built into stitching (not in the paper). §5.2 moves each photo onto the
// proxy's edges and lines; where the proxy departs from the building by decimetres (every
// modelled proxy), that pull moves whole facades away from where the photos see them. The other
// candidates of a plane are photos that did not supply a given texel: each is a held-out view
// of it, projected with its own calibration exactly as a held-out photo would see the model.
// The stitched texture is kept only where it agrees with them better than the unstitched
// overlay does.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "twintex/core/plane_texture.h"
#include "twintex/views/projected_image.h"

namespace twintex {

struct StitchGuardOptions {
  bool enabled = true;  // stitch.guard
  int window = 9;       // stitch.guard_window: texels, side of the local correlation window
  // stitch.guard_min_texels: compared texels (summed over the photos) below which there is no
  // evidence either way and the overlay is kept.
  int min_texels = 2000;
  // stitch.guard_min_gain: the stitched texture is kept only when its mean correlation beats
  // the overlay's by at least this much (smaller differences are within the measure's noise
  // across photos; the overlay moves nothing the photos did not put there).
  double min_gain = 0.01;
  // stitch.guard_warp_slack: before the composition (illumination, seams, blend) the guard
  // judges the selected views as warped, each on the overlay's texels it gave; stitching goes on
  // only when they beat the overlay by at least min_gain - warp_slack. The composition moves no
  // texel, so it changes the correlations little; on the planes the guard refuses it is most of
  // the stitching's time.
  double warp_slack = 0.01;
  std::string Check() const;
};

struct StitchGuardResult {
  double stitched = 0, overlay = 0;  // mean local ZNCC of the luminance with the other photos
  size_t texels = 0;                 // texel-photo pairs compared
  int photos = 0;                    // candidates that took part
  bool keep_stitched = false;
  std::string reason;
  nlohmann::json ToJson() const;
};

// Compares `stitched` and `overlay` (both cropped by `margin` texels from the candidates'
// raster, with PlaneTexture::source) against every candidate over the texels that it sees, that
// both textures observed from the same photo and that it gave to neither, in local windows of
// texture detail (the candidate's local standard deviation at least 2 grey levels).
StitchGuardResult GuardStitching(const PlaneCandidates& candidates, int margin,
                                 const PlaneTexture& stitched, const PlaneTexture& overlay,
                                 const StitchGuardOptions& options);

// The overlay (cropped by `margin`) with each texel that selected view n gave it
// (`view_candidates[n]`, its PlaneTexture::source) taken from `images[n]` where `masks[n]` is
// set and unobserved where it is not: what the warps alone do to the overlay. `images` and
// `masks` span the candidates' raster, margin included.
PlaneTexture WarpedOverlay(const PlaneTexture& overlay, int margin,
                           const std::vector<size_t>& view_candidates,
                           const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& masks);

// Whether the warps are worth composing: GuardStitching of WarpedOverlay against the overlay,
// kept (keep_stitched) when the warped views beat it by min_gain - warp_slack.
StitchGuardResult GuardWarps(const PlaneCandidates& candidates, int margin,
                             const PlaneTexture& overlay,
                             const std::vector<size_t>& view_candidates,
                             const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& masks,
                             const StitchGuardOptions& options);

}  // namespace twintex
