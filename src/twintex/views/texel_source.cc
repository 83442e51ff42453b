#include "twintex/views/texel_source.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "twintex/core/local_distance.h"

namespace twintex {
namespace {

// Per candidate, the column of its resolution cells under each texel column (empty: it takes
// no part: no texel seen, or no resolution grid).
std::vector<std::vector<int>> CellColumns(const PlaneCandidates& c) {
  std::vector<std::vector<int>> columns(c.images.size());
  const int width = c.region.cols;
  for (size_t j = 0; j < c.images.size(); ++j) {
    const ProjectedImage& p = c.images[j];
    if (p.mask.empty() || p.resolution.empty() || cv::countNonZero(p.mask) == 0) continue;
    const int cell = std::max(1, p.resolution_cell);
    columns[j].resize(width);
    for (int x = 0; x < width; ++x) columns[j][x] = std::min(x / cell, p.resolution.cols - 1);
  }
  return columns;
}

// The rows [y0, y1) of `p`'s Roi() (empty where they do not meet).
std::pair<int, int> RowsOf(const ProjectedImage& p, int y0, int y1) {
  const cv::Rect roi = p.Roi();
  return {std::max(y0, roi.y), std::min(y1, roi.y + roi.height)};
}

// The finest resolution among the candidates that see each texel of rows [y0, y1) (CV_32F, a
// row per raster row from y0; 0 where none sees it).
cv::Mat FinestResolution(const PlaneCandidates& c, const std::vector<std::vector<int>>& columns,
                         int y0, int y1) {
  cv::Mat finest(y1 - y0, c.region.cols, CV_32F, cv::Scalar(0));
  for (size_t j = 0; j < c.images.size(); ++j) {
    if (columns[j].empty()) continue;
    const ProjectedImage& p = c.images[j];
    const int cell = std::max(1, p.resolution_cell);
    const cv::Rect roi = p.Roi();
    const auto [from, to] = RowsOf(p, y0, y1);
    for (int y = from; y < to; ++y) {
      const uchar* m = p.mask.ptr<uchar>(y - roi.y);
      const float* r = p.resolution.ptr<float>(std::min(y / cell, p.resolution.rows - 1));
      float* f = finest.ptr<float>(y - y0);
      for (int x = roi.x; x < roi.x + roi.width; ++x)
        if (m[x - roi.x]) f[x] = std::max(f[x], r[columns[j][x]]);
    }
  }
  return finest;
}

}  // namespace

cv::Mat ChooseTexelSources(const PlaneCandidates& c, const std::vector<size_t>& order,
                           double min_resolution_ratio) {
  const cv::Size size = c.region.size();
  cv::Mat source(size, CV_16S, cv::Scalar(-1));
  const std::vector<std::vector<int>> columns = CellColumns(c);
  // In bands of rows, in parallel (each texel's choice is its own): the finest resolution and
  // the chosen view's cos_angle are held for a band, not for the plane (8 bytes a texel: on
  // herz-jesu-P8's front wall 43 MB of the run's peak).
  constexpr int kBand = 64;
  tbb::parallel_for(0, (size.height + kBand - 1) / kBand, [&](int band) {
    const int y0 = band * kBand, y1 = std::min(size.height, y0 + kBand);
    const cv::Mat floor = FinestResolution(c, columns, y0, y1) * min_resolution_ratio;
    cv::Mat best(y1 - y0, size.width, CV_32F, cv::Scalar(-1));  // the chosen view's cos_angle
    for (size_t j : order) {
      if (columns[j].empty()) continue;
      const ProjectedImage& p = c.images[j];
      const int cell = std::max(1, p.resolution_cell);
      const std::vector<int>& col = columns[j];
      const cv::Rect roi = p.Roi();
      const auto [from, to] = RowsOf(p, y0, y1);
      for (int y = from; y < to; ++y) {
        const int row = std::min(y / cell, p.resolution.rows - 1);
        const uchar* m = p.mask.ptr<uchar>(y - roi.y);
        const float* r = p.resolution.ptr<float>(row);
        const float* a = p.cos_angle.empty() ? nullptr : p.cos_angle.ptr<float>(row);
        const float* f = floor.ptr<float>(y - y0);
        float* b = best.ptr<float>(y - y0);
        int16_t* s = source.ptr<int16_t>(y);
        for (int x = roi.x; x < roi.x + roi.width; ++x) {
          if (!m[x - roi.x]) continue;
          const float frontal = a ? a[col[x]] : 0.0f;
          const float score = r[col[x]] >= f[x] ? frontal : -1.0f;
          if (score > b[x]) b[x] = score, s[x] = static_cast<int16_t>(j);
        }
      }
    }
  });
  return source;
}

void BlendTexelSources(const PlaneCandidates& c, double min_resolution_ratio, double feather_texels,
                       cv::Mat* image, int margin) {
  const std::vector<std::vector<int>> columns = CellColumns(c);
  const int width = c.region.cols, height = c.region.rows;
  const int halo = static_cast<int>(std::ceil(std::max(0.0, feather_texels)));
  constexpr int kBand = 64;
  const int inner_height = height - 2 * margin;
  tbb::parallel_for(0, (inner_height + kBand - 1) / kBand, [&](int band) {
    const int y0 = margin + band * kBand, y1 = std::min(height - margin, y0 + kBand);
    const cv::Mat floor = FinestResolution(c, columns, y0, y1) * min_resolution_ratio;
    cv::Mat sum(y1 - y0, width, CV_32FC4, cv::Scalar::all(0));  // colour x weight, weight
    for (size_t j = 0; j < c.images.size(); ++j) {
      if (columns[j].empty() || c.images[j].cos_angle.empty()) continue;
      const ProjectedImage& p = c.images[j];
      const cv::Rect roi = p.Roi();
      const auto [from, to] = RowsOf(p, y0, y1);
      if (from >= to) continue;
      // Distance to the nearest texel this view does not see (beyond its rect it sees none).
      const cv::Mat distance =
          halo > 0 ? DistanceWithin(p.mask, halo, Outside::kZero, {from - roi.y, to - roi.y})
                   : cv::Mat();
      const int cell = std::max(1, p.resolution_cell);
      const std::vector<int>& col = columns[j];
      for (int y = from; y < to; ++y) {
        const int row = std::min(y / cell, p.resolution.rows - 1);
        const uchar* m = p.mask.ptr<uchar>(y - roi.y);
        const cv::Vec3b* colour = p.image.ptr<cv::Vec3b>(y - roi.y);
        const float* r = p.resolution.ptr<float>(row);
        const float* a = p.cos_angle.ptr<float>(row);
        const float* f = floor.ptr<float>(y - y0);
        const float* d = halo > 0 ? distance.ptr<float>(y - from) : nullptr;
        cv::Vec4f* s = sum.ptr<cv::Vec4f>(y - y0);
        for (int x = roi.x; x < roi.x + roi.width; ++x) {
          const int i = x - roi.x;
          if (!m[i] || r[col[x]] < f[x]) continue;
          float w = std::max(a[col[x]], 1e-3f);
          if (d) w *= std::min(1.0f, d[i] / static_cast<float>(feather_texels));
          const cv::Vec3b& v = colour[i];
          s[x] += cv::Vec4f(w * v[0], w * v[1], w * v[2], w);
        }
      }
    }
    for (int y = y0; y < y1; ++y) {
      const cv::Vec4f* s = sum.ptr<cv::Vec4f>(y - y0);
      cv::Vec3b* out = image->ptr<cv::Vec3b>(y - margin);
      for (int x = margin; x < width - margin; ++x)
        if (s[x][3] > 0)
          for (int k = 0; k < 3; ++k)
            out[x - margin][k] = cv::saturate_cast<uchar>(s[x][k] / s[x][3]);
    }
  });
}

}  // namespace twintex
