#include "twintex/views/texel_source.h"

#include <algorithm>

namespace twintex {

cv::Mat ChooseTexelSources(const PlaneCandidates& c, const std::vector<size_t>& order,
                           double min_resolution_ratio) {
  const cv::Size size = c.region.size();
  cv::Mat source(size, CV_16S, cv::Scalar(-1));
  // Per candidate, the column of its visibility cells under each texel column (-1: it takes no
  // part: no texel seen, or no resolution grid).
  std::vector<std::vector<int>> columns(c.images.size());
  cv::Mat finest(size, CV_32F, cv::Scalar(0));
  for (size_t j = 0; j < c.images.size(); ++j) {
    const ProjectedImage& p = c.images[j];
    if (p.mask.empty() || p.resolution.empty() || cv::countNonZero(p.mask) == 0) continue;
    const int cell = std::max(1, p.resolution_cell);
    columns[j].resize(size.width);
    for (int x = 0; x < size.width; ++x) columns[j][x] = std::min(x / cell, p.resolution.cols - 1);
    const cv::Rect roi = p.Roi();  // the mask is 0 outside it
    for (int y = roi.y; y < roi.y + roi.height; ++y) {
      const uchar* m = p.mask.ptr<uchar>(y - roi.y);
      const float* r = p.resolution.ptr<float>(std::min(y / cell, p.resolution.rows - 1));
      float* f = finest.ptr<float>(y);
      for (int x = roi.x; x < roi.x + roi.width; ++x)
        if (m[x - roi.x]) f[x] = std::max(f[x], r[columns[j][x]]);
    }
  }
  const cv::Mat floor = finest * min_resolution_ratio;
  cv::Mat best(size, CV_32F, cv::Scalar(-1));  // the chosen view's cos_angle
  for (size_t j : order) {
    if (columns[j].empty()) continue;
    const ProjectedImage& p = c.images[j];
    const int cell = std::max(1, p.resolution_cell);
    const std::vector<int>& col = columns[j];
    const cv::Rect roi = p.Roi();
    for (int y = roi.y; y < roi.y + roi.height; ++y) {
      const int row = std::min(y / cell, p.resolution.rows - 1);
      const uchar* m = p.mask.ptr<uchar>(y - roi.y);
      const float* r = p.resolution.ptr<float>(row);
      const float* a = p.cos_angle.empty() ? nullptr : p.cos_angle.ptr<float>(row);
      const float* f = floor.ptr<float>(y);
      float* b = best.ptr<float>(y);
      int16_t* s = source.ptr<int16_t>(y);
      for (int x = roi.x; x < roi.x + roi.width; ++x) {
        if (!m[x - roi.x]) continue;
        const float frontal = a ? a[col[x]] : 0.0f;
        const float score = r[col[x]] >= f[x] ? frontal : -1.0f;
        if (score > b[x]) b[x] = score, s[x] = static_cast<int16_t>(j);
      }
    }
  }
  return source;
}

}  // namespace twintex
