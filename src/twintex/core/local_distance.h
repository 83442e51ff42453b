// Distances to the nearest zero pixel that matter only up to a short reach (a blend's feather, a
// seam's band): cv::distanceTransform's (L2, 5x5 chamfer) values, taken per tile.
#pragma once

#include <opencv2/core.hpp>

namespace twintex {

// Where the image ends, for the pixels near its border: a zero pixel beyond it, or nothing.
enum class Outside { kZero, kNothing };

// For rows `rows` of `mask` (CV_8UC1), the distance of each pixel to the nearest zero pixel of
// `mask`, as cv::distanceTransform(mask, DIST_L2, DIST_MASK_5) gives it, where it is at most
// `reach`; above `reach` (reach + 1) elsewhere. CV_32F, rows.size() x mask.cols.
//
// A chamfer distance up to `reach` depends only on the zero pixels within `reach` (the chamfer
// norm is at least the chessboard norm): each tile takes its own transform over itself and a
// `reach` around it, and a tile with no zero pixel there is skipped. Most are (a view's mask, a
// seam), and whole-raster transforms cost the blend and the seams much of their time.
cv::Mat DistanceWithin(const cv::Mat& mask, int reach, Outside outside,
                       cv::Range rows = cv::Range::all());

// DistanceWithin(mask, reach, outside) <= reach as CV_8UC1 255 / 0, over all rows, without a
// float buffer of the whole mask.
cv::Mat WithinDistance(const cv::Mat& mask, int reach, Outside outside);

}  // namespace twintex
