// Which candidate's photo gives each texel that several see (ours; the paper overlays the
// selected views in selection order, §4). The proxy flattens relief and is off by decimetres,
// and a texel's displacement in another view grows with the tangent of the angle its photo saw
// it at: of the views that resolve a texel nearly as finely as the finest, the most frontal one
// gives it.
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

}  // namespace twintex
