// Orthographic rendering along a plane's normal: the rectified view of a plane, texel by texel.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "twintex/core/plane_raster.h"
#include "twintex/render/renderer.h"

namespace twintex {

struct OrthographicResult {
  cv::Mat color;     // CV_8UC3 BGR, black where nothing textured was hit
  cv::Mat hit;       // CV_8UC1, 255 where a textured surface was hit
  cv::Mat distance;  // CV_32FC1, distance from the start point (offset along the normal)
};

// Casts, for every texel (where `region` is non-zero, or all texels if empty), a ray from
// `offset` in front of the plane back along -normal and records the first hit. The raster is in
// world coordinates; the renderer's origin is subtracted.
OrthographicResult RenderOrthographic(const Renderer& renderer, const PlaneRaster& raster,
                                      double offset, const cv::Mat& region = cv::Mat());

}  // namespace twintex
