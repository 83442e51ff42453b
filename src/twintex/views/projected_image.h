// Candidate views of a plane and their projections onto it (paper §4, "View selection": frustum
// culling, visibility, angle and distance filters, then the projected regions R_j).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "twintex/core/memory_budget.h"
#include "twintex/core/plane_raster.h"
#include "twintex/planes/plane.h"
#include "twintex/scene/photo_cache.h"
#include "twintex/scene/ray_caster.h"
#include "twintex/scene/scene.h"

namespace twintex {

struct ViewOptions {
  double max_view_angle_deg = 85;   // views.max_angle_deg (filtering)
  double max_texel_angle_deg = 75;  // views.max_angle_deg (per texel)
  // views.max_grazing_angle_deg: texels seen at up to this angle (beyond max_texel_angle_deg)
  // are kept in ProjectedImage::grazing. View selection (§4) and stitching use only `mask`;
  // what no selected photo saw is then textured from the best grazing view (views/grazing_fill)
  // instead of inpainted. Not in the paper, whose 75 deg leaves ground seen from the ground
  // (75-88 deg) to inpainting.
  double max_grazing_angle_deg = 88;
  double max_distance_factor = 2.0;        // views.max_distance_factor (filtering), x scene scale
  double max_texel_distance_factor = 1.5;  // same, per texel
  double min_visible_fraction = 0.001;     // views.min_visible_fraction
  double texel_size = 0;                   // scene units; 0: median ground sampling distance
  int max_texture_size = 8192;             // texels along the longer side of a plane texture
  // Visibility is ray cast once per cell x cell texels, at most visibility_cell a side and
  // finer where that leaves under visibility_min_cells cells: a coarse raster's cells would
  // be metres wide (0.86 m texels on a ground seen from the ground made 3.4 m cells).
  int visibility_cell = 4;
  int visibility_min_cells = 65536;
  // Bounded memory: a plane's raster and its candidates (about 6 bytes a texel each) stay
  // under this; to fit, stitching is left out (`stitching`), then each visibility cell keeps
  // only its best candidates (PlaneCandidates::views_per_cell), then the texel is coarsened.
  int max_plane_memory_mb = 4096;
  // Stitching (§5.2) extends each projection by a margin of this fraction of the boundary's
  // bounding-box diagonal; the region and visibility masks stay inside the polygon.
  double margin_fraction = 0;
  // The plane will be stitched: its raster holds stitching's buffers too. Where they do not fit
  // the memory limit but the overlay does, the plane is left unstitched (no margin) before its
  // texel is coarsened (PlaneCandidates::stitch_skipped).
  bool stitching = false;
  // select.compose_min_resolution where select.compose is frontal, else 1: which views of a
  // visibility cell are kept first when the memory limit thins them (PlaneCandidates::
  // views_per_cell): those that composing could give its texels.
  double compose_min_resolution = 0.5;
  std::string Check() const;
};

// R_j: one candidate view rectified onto the plane's raster. Bounded memory: a candidate holds
// `image`, `mask`, `grazing` and `occluded` over Roi() only, the bounding box of the texels it
// sees (plus a few texels, so that filters there read what the whole raster would give): a
// ground seen by a hundred photos, each seeing a street of it, no longer holds a hundred
// whole rasters. Stitching, which reaches beyond the mask, re-projects the selected ones over
// the whole raster (ProjectOverRaster).
struct ProjectedImage {
  size_t view_index = 0;
  std::string name;
  cv::Point offset{0, 0};  // the raster texel of the matrices' top-left corner
  cv::Mat image;           // CV_8UC3, Roi()'s size
  cv::Mat mask;            // CV_8UC1, 255 where the texel is visible in this view
  // CV_8UC1, 255 where the photo covers the texel (its bilinear sample lies wholly inside the
  // photo); over the whole raster, set by ProjectOverRaster only (empty before).
  cv::Mat frame;
  // CV_8UC1, taken from `mask`: an occluder hides the plane (MaskOccluders); empty: none.
  cv::Mat occluded;
  // CV_8UC1, 255 where visible at up to max_grazing_angle_deg (mask's superset before the
  // occluders); empty where that is `mask` (a view that sees no texel of the plane beyond
  // max_texel_angle_deg; one byte a texel of each of a wall's candidates): read it by
  // Grazing(), without `occluded`'s texels.
  cv::Mat grazing;
  const cv::Mat& Grazing() const { return grazing.empty() ? mask : grazing; }
  cv::Rect Roi() const { return {offset, mask.size()}; }
  // How the photo was projected, for ProjectOverRaster: its reduction (PhotoCache), the blur
  // before sampling, and the raster texel index -> photo pixel index homography of the warp.
  int reduction = 1;
  double blur_sigma = 0;
  cv::Matx33d texel_to_pixel = cv::Matx33d::eye();
  // CV_32F, one value per visibility cell (ViewOptions::visibility_cell): photo pixels per metre
  // on the plane, f sqrt(cos angle) / distance (the side of a square of the area one pixel's
  // footprint covers, inverted); 0 where the cell is not visible.
  cv::Mat resolution;
  // CV_32F, per visibility cell: the cosine of the angle between the ray to the cell and the
  // plane's normal (how frontally the photo sees it); 0 where the cell is not visible.
  cv::Mat cos_angle;
  int resolution_cell = 1;      // texels per cell of `resolution` and `cos_angle`
  double visible_fraction = 0;  // of the plane's area
  // Unit viewing direction, camera centre to where the view looks at the plane (the mean of
  // the plane samples in its frame).
  Eigen::Vector3d direction;
  // Scene units per pixel where the view looks at the plane, along the viewing direction (the
  // footprint's longer side): distance / (f cos angle), the angle's cosine at least 0.1.
  double gsd = 0;
  bool pose_refined = false;  // the photo's pose was refined to the proxy's edges (stitch/)
  size_t Bytes() const;       // of its matrices
};

struct PlaneCandidates {
  // The working-set estimate behind views.max_plane_memory_mb and the run's memory gate: per
  // texel of the raster without stitching (region, selection's composites, the overlay, grazing
  // fill and inpainting) and what stitching adds (the selected views over the whole raster, the
  // warps, the stitched composite, seam blending and the guard), per texel of a candidate's
  // Roi() (image, mask, grazing, occluded), per visibility cell of a candidate (grids of
  // FindCandidates).
  static constexpr double kRasterBytesPerTexel = 40, kStitchBytesPerTexel = 56,
                          kCandidateBytesPerTexel = 6, kGridBytesPerCell = 10;
  PlaneRaster raster;  // local frame, margin included
  int margin = 0;      // texels of margin on every side of the polygon's bounding box
  // What set the texel where it is coarser than asked: "" (as asked, or the median GSD),
  // "max_texture_size", or "memory" (ViewOptions::max_plane_memory_mb).
  std::string texel_limit;
  // ViewOptions::stitching was asked but the plane is left to the overlay: stitching's buffers
  // did not fit the memory limit (a coarser texel would cost more than stitching gains on most
  // planes: bench/RESULTS.md).
  bool stitch_skipped = false;
  // Where the plane still did not fit without stitching: each visibility cell kept only its
  // this many candidates (those composing prefers first, FindCandidates) before the texel was
  // coarsened; 0: all kept.
  int views_per_cell = 0;
  cv::Mat region;  // CV_8UC1, 255 inside the plane's polygon
  std::vector<ProjectedImage> images;
  size_t estimated_bytes = 0;  // the working-set estimate (above)
  // Its parts that the plane holds to the end (the raster's, kRasterBytesPerTexel) and that
  // stitching adds (kStitchBytesPerTexel; 0 without stitching); the rest is the candidates'.
  size_t estimated_raster_bytes = 0, estimated_stitch_bytes = 0;
  // The run's memory gate admitted the plane while this lives; the plane shrinks it as its
  // working set shrinks (TexturePlane).
  std::shared_ptr<MemoryGate::Admission> admitted;
  double admission_wait_seconds = 0;  // how long the plane waited for the gate
  // The raster less its margin (where no mask reaches). Per-cell statistics (occluders, photo
  // consistency) lay their cells from its corner, so that they fall on the same texels with a
  // stitching margin as without, and a plane's views are chosen the same way in both.
  cv::Rect Inner() const {
    const int m = std::clamp(margin, 0, std::min(raster.width, raster.height) / 2);
    return cv::Rect(m, m, raster.width - 2 * m, raster.height - 2 * m);
  }
};

// The raster of a plane: texels of `texel` scene units over its bounding box, `margin` texels
// more on every side; and the texels whose centre lies inside its polygon.
PlaneRaster MakePlaneRaster(const Plane& plane, double texel, int margin = 0);
cv::Mat PlaneRegion(const Plane& plane, const PlaneRaster& raster);

// The views (indices into scene.views) not in `excluded` that pass the view-level filters of
// `plane` (§4: in front, angle, distance, frustum): FindCandidates' first step, cheap (no ray
// casting, no photo), for planning which planes share photos.
std::vector<size_t> CandidateViews(const Plane& plane, const Scene& scene,
                                   const std::vector<bool>& excluded, double scene_scale,
                                   const ViewOptions& options);

// Finds the candidates of `plane` among the views not in `excluded` and projects them. With a
// `gate`, waits until it admits the plane's estimated working set (PlaneCandidates::admitted).
// `scene_scale` is the proxy's bounding-box diagonal; `occluders` ray-casts the proxy (and a
// dense mesh if given).
PlaneCandidates FindCandidates(const Plane& plane, const Scene& scene,
                               const std::vector<bool>& excluded, const RayCaster& occluders,
                               double scene_scale, PhotoCache* photos, const ViewOptions& options,
                               MemoryGate* gate = nullptr);

// Re-projects candidate `p` of `c` over the whole raster (image and frame; its masks padded
// with zeros): what stitching (§5.2) needs of the selected views, whose warp reaches beyond
// what they see. The values inside Roi() are those FindCandidates gave.
void ProjectOverRaster(ProjectedImage* p, const PlaneCandidates& c, PhotoCache* photos);

// `part` (whose top-left is raster texel `part_offset`) placed on a zero matrix covering `rect`
// of the raster: what lies outside `part` is 0.
cv::Mat PlacedOn(const cv::Mat& part, cv::Point part_offset, const cv::Rect& rect);

}  // namespace twintex
