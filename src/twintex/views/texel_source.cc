#include "twintex/views/texel_source.h"

#include <algorithm>

namespace twintex {

namespace {

// Reads a per-cell grid of a candidate (resolution or cos_angle) at texels: row(y)[column[x]].
struct CellGrid {
  const cv::Mat* grid = nullptr;
  std::vector<int> column;
  int cell = 1;
  CellGrid(const ProjectedImage& p, const cv::Mat& g, int width)
      : grid(&g), column(width), cell(std::max(1, p.resolution_cell)) {
    for (int x = 0; x < width; ++x) column[x] = std::min(x / cell, g.cols - 1);
  }
  const float* Row(int y) const { return grid->ptr<float>(std::min(y / cell, grid->rows - 1)); }
};

}  // namespace

cv::Mat ChooseTexelSources(const PlaneCandidates& c, const std::vector<cv::Mat>& usable,
                           const std::vector<size_t>& order, double min_resolution_ratio) {
  cv::Size size;
  for (const cv::Mat& u : usable)
    if (!u.empty()) size = u.size();
  cv::Mat source(size, CV_16S, cv::Scalar(-1));
  if (size.area() == 0) return source;
  std::vector<bool> takes_part(c.images.size(), false);
  std::vector<CellGrid> resolution, cos_angle;
  resolution.reserve(c.images.size());
  cos_angle.reserve(c.images.size());
  cv::Mat finest(size, CV_32F, cv::Scalar(0));
  for (size_t j = 0; j < c.images.size(); ++j) {
    const ProjectedImage& p = c.images[j];
    resolution.emplace_back(p, p.resolution, size.width);
    cos_angle.emplace_back(p, p.cos_angle, size.width);
    takes_part[j] = !usable[j].empty() && !p.resolution.empty() && cv::countNonZero(usable[j]) > 0;
    if (!takes_part[j]) continue;
    for (int y = 0; y < size.height; ++y) {
      const uchar* u = usable[j].ptr<uchar>(y);
      const float* r = resolution[j].Row(y);
      float* f = finest.ptr<float>(y);
      for (int x = 0; x < size.width; ++x)
        if (u[x]) f[x] = std::max(f[x], r[resolution[j].column[x]]);
    }
  }
  const cv::Mat floor = finest * min_resolution_ratio;
  cv::Mat best(size, CV_32F, cv::Scalar(-1));  // the chosen view's cos_angle
  for (size_t j : order) {
    if (!takes_part[j]) continue;
    const std::vector<int>& col = resolution[j].column;
    for (int y = 0; y < size.height; ++y) {
      const uchar* u = usable[j].ptr<uchar>(y);
      const float* r = resolution[j].Row(y);
      const float* a = c.images[j].cos_angle.empty() ? nullptr : cos_angle[j].Row(y);
      const float* f = floor.ptr<float>(y);
      float* b = best.ptr<float>(y);
      int16_t* s = source.ptr<int16_t>(y);
      for (int x = 0; x < size.width; ++x) {
        if (!u[x]) continue;
        const float rx = r[col[x]];
        const float frontal = a ? a[col[x]] : 0.0f;
        const float score = rx >= f[x] ? frontal : -1.0f;
        if (score > b[x]) b[x] = score, s[x] = static_cast<int16_t>(j);
      }
    }
  }
  return source;
}

}  // namespace twintex
