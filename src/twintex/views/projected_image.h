// Candidate views of a plane and their projections onto it (paper §4, "View selection": frustum
// culling, visibility, angle and distance filters, then the projected regions R_j).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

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
  // Bounded memory: a plane's raster times its candidates (about 6 bytes a texel each) stays
  // under this; a finer texel is coarsened to fit.
  int max_plane_memory_mb = 4096;
  // Stitching (§5.2) extends each projection by a margin of this fraction of the boundary's
  // bounding-box diagonal; the region and visibility masks stay inside the polygon.
  double margin_fraction = 0;
  std::string Check() const;
};

// R_j: one candidate view rectified onto the plane's raster.
struct ProjectedImage {
  size_t view_index = 0;
  std::string name;
  cv::Mat image;     // CV_8UC3, the plane raster's size
  cv::Mat mask;      // CV_8UC1, 255 where the texel is visible in this view
  cv::Mat frame;     // CV_8UC1, 255 where the photo covers the texel (one-texel fringe excluded)
  cv::Mat occluded;  // CV_8UC1, taken from `mask`: an occluder hides the plane (MaskOccluders)
  cv::Mat grazing;   // CV_8UC1, 255 where visible at up to max_grazing_angle_deg (mask's superset)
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
};

struct PlaneCandidates {
  PlaneRaster raster;  // local frame, margin included
  int margin = 0;      // texels of margin on every side of the polygon's bounding box
  // What set the texel where it is coarser than asked: "" (as asked, or the median GSD),
  // "max_texture_size", or "memory" (ViewOptions::max_plane_memory_mb).
  std::string texel_limit;
  cv::Mat region;  // CV_8UC1, 255 inside the plane's polygon
  std::vector<ProjectedImage> images;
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

// Finds the candidates of `plane` among the views not in `excluded` and projects them.
// `scene_scale` is the proxy's bounding-box diagonal; `occluders` ray-casts the proxy (and a
// dense mesh if given).
PlaneCandidates FindCandidates(const Plane& plane, const Scene& scene,
                               const std::vector<bool>& excluded, const RayCaster& occluders,
                               double scene_scale, PhotoCache* photos, const ViewOptions& options);

}  // namespace twintex
