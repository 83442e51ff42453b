// PlaneTexture: the texture of one proxy polygon on its raster, the result type of the per-plane
// stages (overlay §4, stitching §5.2, optimisation §5.3) that the atlas packs.
#pragma once

#include <opencv2/core.hpp>

#include "twintex/core/plane_raster.h"

namespace twintex {

struct PlaneTexture {
  int plane = -1;
  PlaneRaster raster;  // local frame
  cv::Mat image;       // CV_8UC3
  cv::Mat observed;    // CV_8UC1, texels a photo gave
  cv::Mat region;      // CV_8UC1, texels inside the plane polygon
  cv::Mat inpainted;   // CV_8UC1, texels filled by inpainting (§5.3); empty: none
  // CV_16S: the candidate (index into PlaneCandidates::images) whose photo gave the texel, -1
  // none; empty when not known (a texture read back from OUT/work).
  cv::Mat source;
  // CV_8UC1, the selection order of the view that gave the texel (Fig. 7): 1 the first view §4
  // selected, 2 the second, ...; kGrazingRank a candidate that only the grazing fill used; 0 no
  // photo. Empty when not known (an older OUT/work entry).
  cv::Mat selection_rank;
  static constexpr uchar kGrazingRank = 255;
};

// The texture without a margin of `margin` texels on every side (the raster moves with it).
inline PlaneTexture CropMargin(const PlaneTexture& t, int margin) {
  if (margin <= 0) return t;
  PlaneTexture out = t;
  const cv::Rect inner(margin, margin, t.image.cols - 2 * margin, t.image.rows - 2 * margin);
  out.image = t.image(inner).clone();
  out.observed = t.observed(inner).clone();
  out.region = t.region(inner).clone();
  if (!t.inpainted.empty()) out.inpainted = t.inpainted(inner).clone();
  if (!t.source.empty()) out.source = t.source(inner).clone();
  if (!t.selection_rank.empty()) out.selection_rank = t.selection_rank(inner).clone();
  out.raster.corner = t.raster.corner + margin * t.raster.texel * (t.raster.u - t.raster.v);
  out.raster.width = inner.width;
  out.raster.height = inner.height;
  return out;
}

}  // namespace twintex
