// Line-guided texture stitching of one plane (paper §5.2): each selected image, in selection
// order, is rigidly aligned to B_i (ICP on LoL0 end points), its LoL1 matched to B_i and to the
// lines of the images already stitched, warped with the adaptive mesh, and the warped images
// joined by graph-cut seams and Poisson blending.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "twintex/core/plane_texture.h"
#include "twintex/lines/levels_of_lines.h"
#include "twintex/optimize/illumination.h"
#include "twintex/planes/plane.h"
#include "twintex/stitch/adaptive_mesh.h"
#include "twintex/stitch/edge_registration.h"
#include "twintex/stitch/icp.h"
#include "twintex/stitch/reference_registration.h"
#include "twintex/stitch/seams.h"
#include "twintex/stitch/stitch_guard.h"
#include "twintex/views/view_selection.h"

namespace twintex {

struct StitchOptions {
  bool enabled = true;            // stitch.enabled: false gives the overlay of §4
  double margin_fraction = 0.05;  // stitch.margin_fraction: of B_i's bounding-box diagonal
  double blend_strip = 20;        // blend.strip_width (px, scaled like the line thresholds)
  double max_icp_rms_fraction =
      0.5;                      // fall back when the ICP residual exceeds this x icp.max_distance
  double max_rotation_deg = 5;  // fall back when ICP rotates more than this
  // stitch.min_boundary_agreement: a plane is stitched only where at least this fraction of
  // its boundary edges' clearly seen length lies within 1 px of where the photos' poses put it
  // (pose refinement's verification, BoundaryConfirmed); 0: every plane.
  double min_boundary_agreement = 0.5;
  // stitch.registration: edges (ours, stitch/edge_registration; ICP where B_i is not seen
  // enough) or icp (the paper's).
  enum class Registration { kEdges, kIcp };
  Registration registration = Registration::kEdges;
  EdgeRegistrationOptions edges;
  // registration.refined_max_shift (px): the search radius instead of registration.max_shift
  // for a photo whose pose was refined to the proxy's edges (stitch/pose_refinement); 0: such a
  // photo is not moved at all (synthetic building, true poses: the refined poses are off by
  // 0.1-0.2 texels on the planes, a per-plane search added 0.1-0.3).
  double refined_max_shift = 0;
  double registered_match_distance = 3;  // lines.match_distance_registered: D_l (px) after it
  IlluminationOptions illumination;      // §5.3, before the seams
  LineOptions lines;
  IcpOptions icp;
  WarpOptions warp;
  StitchGuardOptions guard;  // applied by the caller: GuardStitching
  std::string Check() const;
};

// Why a plane's stitching fell back to the overlay.
enum class StitchFallback {
  kNone,
  kIcpResidual,
  kIcpRotation,
  kFoldovers,
  kWarpEnergy,
  kWarpsRefused  // the caller's check of the warped views (WarpedViewsCheck)
};
const char* ToString(StitchFallback fallback);  // "none", "icp_residual", ...

// What happened to one selected image (report.json: stitch.images[]).
struct StitchImageReport {
  std::string view;
  size_t segments = 0, lol0 = 0;  // §5.1: segments inside the photo, LoL0 lines
  IcpResult icp;
  std::optional<ReferenceRegistration> reference;  // tried against the refined photos
  std::optional<EdgeRegistration> edges;           // tried against B_i's edges
  std::string registration;                        // what moved it: pose | reference | edges | icp
  size_t lol1 = 0, lol1_boundary = 0, lol2_clusters = 0, reference_pairs = 0;
  size_t matched_before_refinement = 0, dropped_tiny = 0, merged = 0, extended = 0, connected = 0;
  size_t mesh_vertices = 0, mesh_triangles = 0;
  WarpReport warp;
  nlohmann::json ToJson() const;
};

// A plane's stitching, for report.json's "stitch".
struct StitchReport {
  double texel_px_scale = 0;
  std::string detector;
  int margin = 0;
  PlaneRaster raster;  // the stitching frame, margin included
  std::vector<StitchImageReport> images;
  // The composite (absent after a fallback).
  bool composed = false;
  bool illumination_enabled = false;
  IlluminationReport illumination;
  double seam_step_unadjusted = 0;
  SeamBrightness brightness_unadjusted, brightness_adjusted;
  double cut_cost = 0;
  BlendReport blend;
  StitchFallback fallback = StitchFallback::kNone;
  std::string fallback_detail;  // the image and the figure that failed
  // Wall seconds per step, summed over the images: lines (detection, LoL0), registration,
  // matching (LoL1, LoL2), warp (mesh and Eq. 5), resampling, then once illumination, seams
  // and blend (report.json `stitch.seconds`: where a plane's stitching time goes).
  std::map<std::string, double> seconds;
  nlohmann::json ToJson() const;
};

// Asked once every selected view is warped, before the composition (illumination, seams,
// blend): the warped views and where each is defined, in selection order, over the candidates'
// raster (margin included). A reason stops the stitching (StitchFallback::kWarpsRefused).
using WarpedViewsCheck = std::function<std::optional<std::string>(
    const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& masks)>;

// The stitched texture (margin cropped), or nothing when a check fails (report->fallback says
// which). Debug pictures go to `debug_dir` when it is not empty.
std::optional<PlaneTexture> StitchPlane(const Plane& plane, const PlaneCandidates& candidates,
                                        const Selection& selection, const StitchOptions& options,
                                        StitchReport* report,
                                        const std::filesystem::path& debug_dir = {},
                                        const WarpedViewsCheck& check = {});

}  // namespace twintex
