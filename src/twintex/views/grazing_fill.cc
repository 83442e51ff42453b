#include "twintex/views/grazing_fill.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>

namespace twintex {

GrazingFillReport FillFromGrazingViews(PlaneTexture* t, const PlaneCandidates& c, int margin) {
  GrazingFillReport report;
  const cv::Rect inner(margin, margin, t->image.cols, t->image.rows);
  const cv::Mat todo = t->region & ~t->observed;
  const int region = cv::countNonZero(t->region);
  if (region == 0 || cv::countNonZero(todo) == 0) return report;
  // Per texel, the best-resolving candidate; in bands of texture rows, in parallel (each texel's
  // choice is its own), so that the best resolution so far is a band's (4 bytes a texel of a
  // large wall otherwise).
  cv::Mat best(todo.size(), CV_16S, cv::Scalar(-1));
  constexpr int kBand = 64;
  tbb::parallel_for(0, (todo.rows + kBand - 1) / kBand, [&](int band) {
    const cv::Rect rows(0, band * kBand, todo.cols, std::min(kBand, todo.rows - band * kBand));
    cv::Mat best_resolution(rows.size(), CV_32F, cv::Scalar(0));
    for (size_t j = 0; j < c.images.size(); ++j) {
      const ProjectedImage& p = c.images[j];
      if (p.grazing.empty() || p.resolution.empty()) continue;
      // Raster rect `part`: in the candidate's matrices at part - offset, in the texture's at
      // part - inner.tl().
      const cv::Rect part = p.Roi() & (rows + inner.tl()) & inner;
      if (part.area() == 0) continue;
      const cv::Rect in_p = part - p.offset, in_t = part - inner.tl();
      cv::Mat usable = p.grazing(in_p) & todo(in_t);
      if (!p.occluded.empty()) usable &= ~p.occluded(in_p);
      const int cell = std::max(1, p.resolution_cell);
      for (int y = 0; y < usable.rows; ++y) {
        const uchar* u = usable.ptr<uchar>(y);
        const float* res = p.resolution.ptr<float>((y + part.y) / cell);
        float* br = best_resolution.ptr<float>(y + in_t.y - rows.y);
        int16_t* b = best.ptr<int16_t>(y + in_t.y);
        for (int x = 0; x < usable.cols; ++x) {
          const int xr = x + part.x, xt = x + in_t.x;  // raster, texture
          if (u[x] && res[xr / cell] > br[xt])
            br[xt] = res[xr / cell], b[xt] = static_cast<int16_t>(j);
        }
      }
    }
  });
  if (t->source.empty()) t->source = cv::Mat(todo.size(), CV_16S, cv::Scalar(-1));
  const cv::Mat textured = t->observed.clone();
  int filled = 0;
  for (size_t j = 0; j < c.images.size(); ++j) {
    const ProjectedImage& p = c.images[j];
    const cv::Rect part = p.Roi() & inner;  // as above
    if (part.area() == 0) continue;
    const cv::Rect in_p = part - p.offset, in_t = part - inner.tl();
    const cv::Mat take = best(in_t) == static_cast<int>(j);
    const int n = cv::countNonZero(take);
    if (n == 0) continue;
    const cv::Mat photo = p.image(in_p);
    // The gain that brings this photo to the texture's colours where both exist (exposure and
    // white balance differ between photos; §5.3's adjustment ran on the selected ones only).
    cv::Mat overlap = p.grazing(in_p) & textured(in_t);
    if (!p.occluded.empty()) overlap &= ~p.occluded(in_p);
    cv::Vec3d gain(1, 1, 1);
    if (cv::countNonZero(overlap) >= 64) {
      const cv::Scalar a = cv::mean(t->image(in_t), overlap), b = cv::mean(photo, overlap);
      for (int k = 0; k < 3; ++k) gain[k] = std::clamp(b[k] > 1 ? a[k] / b[k] : 1.0, 2 / 3.0, 1.5);
    }
    // Over the box of the texels taken only: a candidate's whole rect in floats was 12 bytes a
    // texel of a large wall (herz-jesu-P8's peak held 48 MB of it).
    const cv::Rect box = cv::boundingRect(take);
    cv::Mat adjusted;
    photo(box).convertTo(adjusted, CV_32FC3);
    cv::multiply(adjusted, cv::Scalar(gain[0], gain[1], gain[2]), adjusted);
    adjusted.convertTo(adjusted, CV_8UC3);
    adjusted.copyTo(t->image(in_t)(box), take(box));
    t->source(in_t).setTo(static_cast<int>(j), take);
    t->observed(in_t) |= take;
    filled += n;
    ++report.photos;
  }
  report.filled_fraction = double(filled) / region;
  return report;
}

}  // namespace twintex
