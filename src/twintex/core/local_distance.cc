#include "twintex/core/local_distance.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

// Calls write(tile, distance) for each tile of rows `rows` (tile in `mask`'s coordinates;
// distance CV_32F of the tile's size, or empty where every distance is above `reach`), the
// tiles in parallel.
template <typename Write>
void ForEachTile(const cv::Mat& mask, int reach, Outside outside, cv::Range rows, Write write) {
  CV_Assert(mask.type() == CV_8UC1 && reach >= 0);
  constexpr int kTile = 128;
  const int from = rows.start, to = rows.end;
  const int h0 = std::max(0, from - reach), h1 = std::min(mask.rows, to + reach);
  const int tiles_x = (mask.cols + kTile - 1) / kTile, tiles_y = (to - from + kTile - 1) / kTile;
  tbb::parallel_for(0, tiles_x * tiles_y, [&](int t) {
    const int x0 = (t % tiles_x) * kTile, x1 = std::min(mask.cols, x0 + kTile);
    const int y0 = from + (t / tiles_x) * kTile, y1 = std::min(to, y0 + kTile);
    const int e0 = std::max(0, x0 - reach), e1 = std::min(mask.cols, x1 + reach);
    const int f0 = std::max(h0, y0 - reach), f1 = std::min(h1, y1 + reach);
    const cv::Rect tile(x0, y0, x1 - x0, y1 - y0), around(e0, f0, e1 - e0, f1 - f0);
    // A zero beyond the image counts where the image's border is within reach.
    const bool border_near =
        outside == Outside::kZero &&
        (y0 - reach < 0 || y1 + reach > mask.rows || x0 - reach < 0 || x1 + reach > mask.cols);
    if (!border_near && cv::countNonZero(mask(around)) == around.area()) {
      write(tile, cv::Mat());
      return;
    }
    cv::Mat distance;
    if (outside == Outside::kZero) {
      // Beyond `around` within the image, a zero frame lies more than `reach` from the tile.
      cv::Mat padded;
      cv::copyMakeBorder(mask(around), padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
      cv::distanceTransform(padded, distance, cv::DIST_L2, cv::DIST_MASK_5);
      distance = distance(tile - around.tl() + cv::Point(1, 1));
    } else {
      cv::distanceTransform(mask(around), distance, cv::DIST_L2, cv::DIST_MASK_5);
      distance = distance(tile - around.tl());
    }
    write(tile, distance);
  });
}

}  // namespace

cv::Mat DistanceWithin(const cv::Mat& mask, int reach, Outside outside, cv::Range rows) {
  if (rows == cv::Range::all()) rows = cv::Range(0, mask.rows);
  cv::Mat out(rows.size(), mask.cols, CV_32F);
  ForEachTile(mask, reach, outside, rows, [&](const cv::Rect& tile, const cv::Mat& distance) {
    cv::Mat target = out(tile - cv::Point(0, rows.start));
    if (distance.empty())
      target.setTo(reach + 1);
    else
      cv::min(distance, reach + 1, target);
  });
  return out;
}

cv::Mat WithinDistance(const cv::Mat& mask, int reach, Outside outside) {
  cv::Mat out(mask.size(), CV_8UC1);
  ForEachTile(mask, reach, outside, cv::Range(0, mask.rows),
              [&](const cv::Rect& tile, const cv::Mat& distance) {
                cv::Mat target = out(tile);
                if (distance.empty())
                  target.setTo(0);
                else
                  cv::compare(distance, reach, target, cv::CMP_LE);
              });
  return out;
}

}  // namespace twintex
