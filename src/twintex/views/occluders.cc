#include "twintex/views/occluders.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace twintex {

std::string OccluderOptions::Check() const {
  if (cell < 1 || cell > 256) return "views.occluder_cell must be 1..256";
  if (!(threshold > 0)) return "views.occluder_threshold must be positive";
  if (min_agreeing < 2) return "views.occluder_min_agreeing must be >= 2";
  if (min_cells < 1 || min_cells > 64) return "views.occluder_min_cells must be 1..64";
  return {};
}

namespace {

// Mean colour per cell of one candidate, where its mask covers at least half of the cell.
struct CellColours {
  std::vector<Eigen::Vector3f> colour;
  std::vector<uint8_t> valid;
};

// Cells of `cell` texels laid from the corner of `inner` (a rect of the raster).
CellColours MeanPerCell(const ProjectedImage& p, const cv::Rect& inner, int cell, int gw, int gh) {
  std::vector<Eigen::Vector3f> sum(static_cast<size_t>(gw) * gh, Eigen::Vector3f::Zero());
  std::vector<int> count(sum.size(), 0);
  const cv::Rect part = p.Roi() & inner;  // the mask is 0 elsewhere
  for (int r = part.y; r < part.y + part.height; ++r) {
    const uchar* m = p.mask.ptr<uchar>(r - p.offset.y);
    const cv::Vec3b* px = p.image.ptr<cv::Vec3b>(r - p.offset.y);
    const size_t row = static_cast<size_t>((r - inner.y) / cell) * gw;
    for (int c = part.x; c < part.x + part.width; ++c) {
      const int x = c - p.offset.x;
      if (m[x]) {
        sum[row + (c - inner.x) / cell] += Eigen::Vector3f(px[x][0], px[x][1], px[x][2]);
        ++count[row + (c - inner.x) / cell];
      }
    }
  }
  CellColours out;
  out.colour.assign(sum.size(), Eigen::Vector3f::Zero());
  out.valid.assign(sum.size(), 0);
  for (int gy = 0; gy < gh; ++gy)
    for (int gx = 0; gx < gw; ++gx) {
      const size_t k = static_cast<size_t>(gy) * gw + gx;
      const int area = (std::min((gx + 1) * cell, inner.width) - gx * cell) *
                       (std::min((gy + 1) * cell, inner.height) - gy * cell);
      if (count[k] == 0 || 2 * count[k] < area) continue;
      out.colour[k] = sum[k] / static_cast<float>(count[k]);
      out.valid[k] = 1;
    }
  return out;
}

// The densest mode of `x`: mean shift from the sample with the highest kernel density
// (Gaussian kernel of `sigma`).
Eigen::Vector3f DensestMode(const std::vector<Eigen::Vector3f>& x, float sigma) {
  const float k = -0.5f / (sigma * sigma);
  size_t best = 0;
  float best_density = -1;
  for (size_t a = 0; a < x.size(); ++a) {
    float d = 0;
    for (const auto& b : x) d += std::exp(k * (x[a] - b).squaredNorm());
    if (d > best_density) best_density = d, best = a;
  }
  Eigen::Vector3f mode = x[best];
  for (int it = 0; it < 5; ++it) {
    Eigen::Vector3f acc = Eigen::Vector3f::Zero();
    float w = 0;
    for (const auto& b : x) {
      const float wi = std::exp(k * (mode - b).squaredNorm());
      acc += wi * b, w += wi;
    }
    mode = acc / w;
  }
  return mode;
}

// Per cell: the candidates far from the consensus (outlier[i][cell]), where one is reached.
// Colours are multiplied by `gain` (per candidate and channel) first.
size_t FindOutliers(const std::vector<CellColours>& cells, const std::vector<Eigen::Vector3f>& gain,
                    const OccluderOptions& o, std::vector<std::vector<uint8_t>>* outlier,
                    std::vector<Eigen::Vector3f>* consensus, std::vector<uint8_t>* decided) {
  const size_t n = cells.size(), m = cells[0].colour.size();
  outlier->assign(n, std::vector<uint8_t>(m, 0));
  consensus->assign(m, Eigen::Vector3f::Zero());
  decided->assign(m, 0);
  const float t2 = static_cast<float>(o.threshold * o.threshold);
  // The cells' colour lists are reused along a range of cells: a pair of vectors per cell was
  // half of a plane's calls to malloc, and its threads queued on the allocator's lock.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, m), [&](const tbb::blocked_range<size_t>& r) {
    std::vector<Eigen::Vector3f> x;
    std::vector<size_t> who;
    x.reserve(n), who.reserve(n);
    for (size_t k = r.begin(); k != r.end(); ++k) {
      x.clear(), who.clear();
      for (size_t i = 0; i < n; ++i)
        if (cells[i].valid[k])
          x.push_back(cells[i].colour[k].cwiseProduct(gain[i])), who.push_back(i);
      if (static_cast<int>(x.size()) < o.min_agreeing) continue;
      const Eigen::Vector3f mode = DensestMode(x, static_cast<float>(o.threshold / 2));
      size_t agreeing = 0;
      for (const auto& c : x) agreeing += (c - mode).squaredNorm() <= t2;
      if (static_cast<int>(agreeing) < o.min_agreeing || 2 * agreeing <= x.size()) continue;
      (*consensus)[k] = mode;
      (*decided)[k] = 1;
      for (size_t j = 0; j < x.size(); ++j)
        if ((x[j] - mode).squaredNorm() > t2) (*outlier)[who[j]][k] = 1;
    }
  });
  return std::count(decided->begin(), decided->end(), 1);
}

// Cells seen by fewer candidates than a consensus needs, where two of them disagree (beyond
// `threshold`): the one whose colour is rare on the plane (a tree's foliage, a car in front of
// a facade) sees an occluder, if the other's colour is at least `kRatio` times as common. How
// common a colour is: its kernel density among the colours the candidates agree on elsewhere
// on the plane (consensus cells, and cells where the candidates seeing them agree).
size_t FindPairOutliers(const std::vector<CellColours>& cells,
                        const std::vector<Eigen::Vector3f>& gain, const OccluderOptions& o,
                        const std::vector<uint8_t>& decided,
                        const std::vector<Eigen::Vector3f>& consensus,
                        std::vector<std::vector<uint8_t>>* outlier) {
  constexpr double kRatio = 4;
  const size_t n = cells.size(), m = cells[0].colour.size();
  const float t2 = static_cast<float>(o.threshold * o.threshold);
  std::vector<Eigen::Vector3f> agreed;
  std::vector<std::pair<size_t, size_t>> pairs;  // cell, first candidate; the second follows
  std::vector<size_t> second, who;
  for (size_t k = 0; k < m; ++k) {
    if (decided[k]) {
      agreed.push_back(consensus[k]);
      continue;
    }
    who.clear();
    for (size_t i = 0; i < n; ++i)
      if (cells[i].valid[k]) who.push_back(i);
    if (who.size() < 2) continue;
    bool all_agree = true;
    Eigen::Vector3f mean = Eigen::Vector3f::Zero();
    for (size_t a : who) {
      mean += cells[a].colour[k].cwiseProduct(gain[a]) / float(who.size());
      for (size_t b : who)
        all_agree = all_agree && (cells[a].colour[k].cwiseProduct(gain[a]) -
                                  cells[b].colour[k].cwiseProduct(gain[b]))
                                         .squaredNorm() <= t2;
    }
    if (all_agree) {
      agreed.push_back(mean);
    } else if (who.size() == 2) {
      pairs.push_back({k, who[0]});
      second.push_back(who[1]);
    }
  }
  if (agreed.size() < 16 || pairs.empty()) return 0;
  // A subsample keeps the density cheap on large planes.
  const size_t step = std::max<size_t>(1, agreed.size() / 4000);
  const float kernel = static_cast<float>(-0.5 / (0.25 * o.threshold * o.threshold));
  auto density = [&](const Eigen::Vector3f& q) {
    double d = 0;
    for (size_t j = 0; j < agreed.size(); j += step)
      d += std::exp(kernel * (q - agreed[j]).squaredNorm());
    return d;
  };
  size_t flagged = 0;
  for (size_t p = 0; p < pairs.size(); ++p) {
    const auto [k, a] = pairs[p];
    const size_t b = second[p];
    const double da = density(cells[a].colour[k].cwiseProduct(gain[a]));
    const double db = density(cells[b].colour[k].cwiseProduct(gain[b]));
    if (db >= kRatio * da && db > 0)
      (*outlier)[a][k] = 1, ++flagged;
    else if (da >= kRatio * db && da > 0)
      (*outlier)[b][k] = 1, ++flagged;
  }
  return flagged;
}

}  // namespace

OccluderReport MaskOccluders(PlaneCandidates* c, const OccluderOptions& o) {
  OccluderReport report;
  const size_t n = c->images.size();
  if (!o.enabled || n < 2) return report;
  const cv::Rect inner = c->Inner();  // cells from its corner
  const int W = inner.width, H = inner.height, s = o.cell;
  const int gw = (W + s - 1) / s, gh = (H + s - 1) / s;
  std::vector<CellColours> cells(n);
  tbb::parallel_for(size_t(0), n,
                    [&](size_t i) { cells[i] = MeanPerCell(c->images[i], inner, s, gw, gh); });

  // Exposure and white balance differ between photos: a first consensus on the raw colours,
  // then each candidate's gain per channel (median ratio over its agreeing cells), then again.
  std::vector<Eigen::Vector3f> gain(n, Eigen::Vector3f::Ones()), consensus;
  std::vector<std::vector<uint8_t>> outlier;
  std::vector<uint8_t> decided;
  FindOutliers(cells, gain, o, &outlier, &consensus, &decided);
  for (size_t i = 0; i < n; ++i) {
    std::vector<float> ratio[3];
    for (size_t k = 0; k < consensus.size(); ++k)
      if (decided[k] && cells[i].valid[k] && !outlier[i][k])
        for (int ch = 0; ch < 3; ++ch)
          if (cells[i].colour[k][ch] > 8)
            ratio[ch].push_back(consensus[k][ch] / cells[i].colour[k][ch]);
    for (int ch = 0; ch < 3; ++ch) {
      if (ratio[ch].size() < 16) continue;
      std::nth_element(ratio[ch].begin(), ratio[ch].begin() + ratio[ch].size() / 2,
                       ratio[ch].end());
      gain[i][ch] = std::clamp(ratio[ch][ratio[ch].size() / 2], 0.5f, 2.0f);
    }
  }
  report.cells = FindOutliers(cells, gain, o, &outlier, &consensus, &decided);
  report.pair_cells = FindPairOutliers(cells, gain, o, decided, consensus, &outlier);

  // Texels: the outlier cells, grown by half a cell (an occluder's fringe shifts a cell's mean
  // less than the threshold), inside each candidate's mask.
  std::vector<cv::Mat> occluded(n);
  cv::Mat unoccluded(c->raster.height, c->raster.width, CV_8UC1, cv::Scalar(0));
  const cv::Mat grow = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(s | 1, s | 1));
  for (size_t i = 0; i < n; ++i) {
    const ProjectedImage& p = c->images[i];
    cv::Mat grid(gh, gw, CV_8UC1, outlier[i].data()), texels;
    if (o.min_cells > 1)
      cv::morphologyEx(
          grid, grid, cv::MORPH_OPEN,
          cv::getStructuringElement(cv::MORPH_RECT, cv::Size(o.min_cells, o.min_cells)));
    const int flagged = cv::countNonZero(grid);
    report.flagged_cells += flagged;
    // Over the candidate's Roi() (what lies outside it is not in its mask).
    occluded[i] = cv::Mat::zeros(p.mask.size(), CV_8UC1);
    if (flagged > 0) {
      cv::resize(grid * 255, texels, cv::Size(gw * s, gh * s), 0, 0, cv::INTER_NEAREST);
      cv::Mat grown(c->raster.height, c->raster.width, CV_8UC1, cv::Scalar(0));
      cv::dilate(texels(cv::Rect(0, 0, W, H)), grown(inner), grow);
      occluded[i] = grown(p.Roi()) & p.mask;
    }
    unoccluded(p.Roi()) |= p.mask & ~occluded[i];
  }
  // Only where another candidate sees the texel unoccluded: nothing becomes unobserved.
  double removed = 0, total = 0;
  const double region = std::max(1, cv::countNonZero(c->region));
  for (size_t i = 0; i < n; ++i) {
    ProjectedImage& p = c->images[i];
    total += cv::countNonZero(p.mask);
    occluded[i] &= unoccluded(p.Roi());
    const int hidden = cv::countNonZero(occluded[i]);
    removed += hidden;
    p.mask &= ~occluded[i];
    if (hidden > 0) p.occluded = occluded[i];  // empty: nothing hidden
    p.visible_fraction = cv::countNonZero(p.mask & c->region(p.Roi())) / region;
  }
  report.removed_fraction = total > 0 ? removed / total : 0;
  return report;
}

}  // namespace twintex
