#include "twintex/views/grazing_fill.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

namespace twintex {

GrazingFillReport FillFromGrazingViews(PlaneTexture* t, const PlaneCandidates& c, int margin) {
  GrazingFillReport report;
  const cv::Rect inner(margin, margin, t->image.cols, t->image.rows);
  const int region = cv::countNonZero(t->region);
  if (region == 0 || cv::countNonZero(t->region & ~t->observed) == 0) return report;
  // A candidate's part of the texture: the raster rect `part`, in the candidate's matrices at
  // in_p = part - offset, in the texture's at in_t = part - inner.tl().
  struct Part {
    cv::Rect in_p, in_t;
  };
  auto part_of = [&](const ProjectedImage& p, const cv::Rect& within) -> std::optional<Part> {
    const cv::Rect part = p.Roi() & within & inner;
    if (part.area() == 0) return std::nullopt;
    return Part{part - p.offset, part - inner.tl()};
  };
  // Whether candidate `p` sees texel x of row y of its part unoccluded at up to the grazing
  // angle.
  auto sees = [](const ProjectedImage& p, const Part& q, int y, int x) {
    return p.Grazing().at<uchar>(q.in_p.y + y, q.in_p.x + x) &&
           (p.occluded.empty() || !p.occluded.at<uchar>(q.in_p.y + y, q.in_p.x + x));
  };
  // Per texel to fill (in the region, not observed), the best-resolving candidate; in bands of
  // texture rows, in parallel (each texel's choice is its own), so that the best resolution so
  // far is a band's (4 bytes a texel of a large wall otherwise). Row loops throughout: the
  // masks of a candidate's whole part were most of this fill's memory, at a large plane's peak.
  cv::Mat best(t->image.size(), CV_16S, cv::Scalar(-1));
  constexpr int kBand = 64;
  tbb::parallel_for(0, (best.rows + kBand - 1) / kBand, [&](int band) {
    const cv::Rect rows(0, band * kBand, best.cols, std::min(kBand, best.rows - band * kBand));
    cv::Mat best_resolution(rows.size(), CV_32F, cv::Scalar(0));
    for (size_t j = 0; j < c.images.size(); ++j) {
      const ProjectedImage& p = c.images[j];
      if (p.resolution.empty() || p.Grazing().empty()) continue;
      const std::optional<Part> q = part_of(p, rows + inner.tl());
      if (!q) continue;
      const int cell = std::max(1, p.resolution_cell);
      for (int y = 0; y < q->in_t.height; ++y) {
        const int yt = y + q->in_t.y, yr = yt + margin;  // texture, raster
        const uchar* region_row = t->region.ptr<uchar>(yt);
        const uchar* observed_row = t->observed.ptr<uchar>(yt);
        const float* res = p.resolution.ptr<float>(yr / cell);
        float* br = best_resolution.ptr<float>(yt - rows.y);
        int16_t* b = best.ptr<int16_t>(yt);
        for (int x = 0; x < q->in_t.width; ++x) {
          const int xt = x + q->in_t.x, xr = xt + margin;
          if (region_row[xt] && !observed_row[xt] && sees(p, *q, y, x) && res[xr / cell] > br[xt])
            br[xt] = res[xr / cell], b[xt] = static_cast<int16_t>(j);
        }
      }
    }
  });
  // Per candidate that gives texels, the gain that brings it to the texture's colours where
  // both exist (exposure and white balance differ between photos; §5.3's adjustment ran on the
  // selected ones only): over the texels it sees that were textured before this fill (observed,
  // and not given a candidate here).
  std::vector<cv::Vec3f> gains(c.images.size(), cv::Vec3f(1, 1, 1));
  std::vector<int> given(c.images.size(), 0);
  tbb::parallel_for(size_t{0}, c.images.size(), [&](size_t j) {
    const ProjectedImage& p = c.images[j];
    const std::optional<Part> q = part_of(p, inner);
    if (!q) return;
    int64_t overlap = 0;
    cv::Vec<int64_t, 3> sum_texture(0, 0, 0), sum_photo(0, 0, 0);
    for (int y = 0; y < q->in_t.height; ++y) {
      const int yt = y + q->in_t.y;
      const int16_t* b = best.ptr<int16_t>(yt);
      const uchar* observed_row = t->observed.ptr<uchar>(yt);
      const cv::Vec3b* texture_row = t->image.ptr<cv::Vec3b>(yt);
      const cv::Vec3b* photo_row = p.image.ptr<cv::Vec3b>(y + q->in_p.y);
      for (int x = 0; x < q->in_t.width; ++x) {
        const int xt = x + q->in_t.x;
        if (b[xt] == static_cast<int>(j)) {
          ++given[j];
        } else if (b[xt] < 0 && observed_row[xt] && sees(p, *q, y, x)) {
          ++overlap;
          for (int k = 0; k < 3; ++k)
            sum_texture[k] += texture_row[xt][k], sum_photo[k] += photo_row[x + q->in_p.x][k];
        }
      }
    }
    if (given[j] == 0 || overlap < 64) return;
    const double scale = 1.0 / double(overlap);  // as cv::mean: the sums times 1 / count
    for (int k = 0; k < 3; ++k) {
      const double a = double(sum_texture[k]) * scale, b = double(sum_photo[k]) * scale;
      gains[j][k] = static_cast<float>(std::clamp(b > 1 ? a / b : 1.0, 2 / 3.0, 1.5));
    }
  });
  if (t->source.empty()) t->source = cv::Mat(t->image.size(), CV_16S, cv::Scalar(-1));
  int filled = 0;
  for (size_t j = 0; j < c.images.size(); ++j) {
    if (given[j] == 0) continue;
    filled += given[j];
    ++report.photos;
    const ProjectedImage& p = c.images[j];
    const Part q = *part_of(p, inner);
    tbb::parallel_for(0, q.in_t.height, [&](int y) {
      const int yt = y + q.in_t.y;
      const int16_t* b = best.ptr<int16_t>(yt);
      const cv::Vec3b* photo_row = p.image.ptr<cv::Vec3b>(y + q.in_p.y);
      for (int x = 0; x < q.in_t.width; ++x) {
        const int xt = x + q.in_t.x;
        if (b[xt] != static_cast<int>(j)) continue;
        const cv::Vec3b& from = photo_row[x + q.in_p.x];
        cv::Vec3b& to = t->image.at<cv::Vec3b>(yt, xt);
        for (int k = 0; k < 3; ++k)
          to[k] = cv::saturate_cast<uchar>(static_cast<float>(from[k]) * gains[j][k]);
        t->source.at<int16_t>(yt, xt) = static_cast<int16_t>(j);
        t->observed.at<uchar>(yt, xt) = 255;
      }
    });
  }
  report.filled_fraction = double(filled) / region;
  return report;
}

}  // namespace twintex
