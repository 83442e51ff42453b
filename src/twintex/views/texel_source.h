// Which candidates' photos give each texel that several see (ours; the paper overlays the
// selected views in selection order, §4). The proxy flattens relief and is off by decimetres,
// and a texel's displacement in another view grows with the tangent of the angle its photo saw
// it at: of the views that resolve a texel nearly as finely as the finest, the most frontal one
// gives it, or (blend) all of them, the frontal ones weighing more. A held-out photo sees that
// relief and error displaced along its own rays; the mean of the views that see a texel well
// is nearer to what it sees than any single photo is (docs/view_selection.md).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "twintex/views/projected_image.h"

namespace twintex {

// Per texel of the candidates' raster, the index of the candidate that gives it (CV_16S, -1
// where no candidate's mask holds it). Of the candidates that see a texel: the finest
// ProjectedImage::resolution there, then the largest ProjectedImage::cos_angle among those at
// least `min_resolution_ratio` x that finest (select.compose_min_resolution), ties to the
// earlier in `order`.
cv::Mat ChooseTexelSources(const PlaneCandidates& candidates, const std::vector<size_t>& order,
                           double min_resolution_ratio);

// The candidates blended (ours, select.compose: blend): each texel of `image` (CV_8UC3, the
// candidates' raster) that a candidate sees becomes the mean of the candidates that see it at
// least `min_resolution_ratio` x the finest ProjectedImage::resolution there, weighted by
// ProjectedImage::cos_angle and, within `feather_texels` of the edge of what a candidate sees,
// by the distance to that edge (no seam where a view ends); other texels are left as they are.
// Works in bands of rows: a few rows of accumulators, not the whole raster's. `margin` > 0:
// `image` is the raster without that many texels on each side (CropMargin's).
void BlendTexelSources(const PlaneCandidates& candidates, double min_resolution_ratio,
                       double feather_texels, cv::Mat* image, int margin = 0);

}  // namespace twintex
