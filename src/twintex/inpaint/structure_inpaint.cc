#include "twintex/inpaint/structure_inpaint.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <random>

#include "twintex/inpaint/shift_labels.h"

namespace twintex {
namespace {

// One pyramid level: the image being completed, what is original (known), and the offset field
// of the hole pixels (source = p + offset, always a known pixel).
struct Level {
  cv::Mat image;  // CV_8UC3, the hole progressively filled
  cv::Mat known;  // CV_8UC1, 255 = original
  cv::Mat hole;   // CV_8UC1, 255 = to fill
  // CV_32SC2 at the coarsest level (the shift labels' graph cut writes it), CV_16SC2 at the
  // finer ones: an offset is bounded by the level's size (the texture's, at most 8192 texels a
  // side), and in 32 bits the finest level's field was 8 bytes a texel of a large wall, the
  // largest part of its inpainting's memory.
  cv::Mat offset;
  cv::Mat filled;  // CV_8UC1, known or filled
};

Level MakeLevel(const cv::Mat& image, const cv::Mat& known, const cv::Mat& hole, bool coarsest) {
  const bool compact = !coarsest && std::max(image.cols, image.rows) <= INT16_MAX;
  return {image.clone(), known, hole,
          cv::Mat(image.size(), compact ? CV_16SC2 : CV_32SC2, cv::Scalar(0, 0)), known.clone()};
}

cv::Point OffsetAt(const cv::Mat& offset, cv::Point p) {
  if (offset.depth() == CV_16S) {
    const cv::Vec2s v = offset.at<cv::Vec2s>(p);
    return {v[0], v[1]};
  }
  const cv::Vec2i v = offset.at<cv::Vec2i>(p);
  return {v[0], v[1]};
}

void SetOffset(cv::Mat* offset, cv::Point p, cv::Point o) {
  if (offset->depth() == CV_16S)
    offset->at<cv::Vec2s>(p) = cv::Vec2s(static_cast<int16_t>(o.x), static_cast<int16_t>(o.y));
  else
    offset->at<cv::Vec2i>(p) = cv::Vec2i(o.x, o.y);
}

class OffsetField {
 public:
  // `sources`: the image the source patches are read from (the level's own by default).
  OffsetField(Level* level, int patch, int step, double coherence, const cv::Mat* sources = nullptr)
      : l_(*level),
        sources_(sources ? *sources : level->image),
        half_(patch / 2),
        step_(step),
        coherence_(coherence) {}

  bool ValidSource(cv::Point p, cv::Point o) const {
    const int x = p.x + o.x, y = p.y + o.y;
    return x >= 0 && y >= 0 && x < l_.known.cols && y < l_.known.rows && l_.known.at<uchar>(y, x);
  }

  // Mean SSD between the patch at p (where filled) and the patch at p + o, plus the coherence
  // cost of differing from the 4-neighbours' offsets (those already set).
  double Cost(cv::Point p, cv::Point o, double bound) const {
    int64_t ssd = 0;
    int n = 0;
    const int W = l_.image.cols, H = l_.image.rows;
    for (int dy = -half_; dy <= half_; dy += step_) {
      const int y = p.y + dy, sy = y + o.y;
      if (y < 0 || y >= H || sy < 0 || sy >= H) continue;
      const uchar* f = l_.filled.ptr<uchar>(y);
      const uchar* a = l_.image.ptr<uchar>(y);
      const uchar* b = sources_.ptr<uchar>(sy);
      for (int dx = -half_; dx <= half_; dx += step_) {
        const int x = p.x + dx, sx = x + o.x;
        if (x < 0 || x >= W || sx < 0 || sx >= W || !f[x]) continue;
        for (int c = 0; c < 3; ++c) {
          const int e = int(a[3 * x + c]) - int(b[3 * sx + c]);
          ssd += e * e;
        }
        ++n;
      }
    }
    double cost = n ? double(ssd) / n : 1e12;
    if (cost >= bound) return cost;
    for (const cv::Point d :
         {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)}) {
      const cv::Point q = p + d;
      if (q.x < 0 || q.y < 0 || q.x >= W || q.y >= H || l_.known.at<uchar>(q) ||
          !l_.filled.at<uchar>(q))
        continue;
      if (OffsetAt(l_.offset, q) != o) cost += coherence_;
    }
    return cost;
  }

  void Set(cv::Point p, cv::Point o) {
    SetOffset(&l_.offset, p, o);
    l_.image.at<cv::Vec3b>(p) = l_.image.at<cv::Vec3b>(p + o);
    l_.filled.at<uchar>(p) = 255;
  }
  cv::Point Get(cv::Point p) const { return OffsetAt(l_.offset, p); }

 private:
  Level& l_;
  const cv::Mat& sources_;
  int half_, step_;
  double coherence_;
};

// The nearest known pixel of every pixel (for offsets that always exist), found on first use:
// a finer level needs it only where no upsampled offset is valid nearby, often nowhere. Held as
// the distance transform's labels and each label's pixel (12 bytes a pixel at most, not the 24
// of a labelled transform plus a full field of positions: the largest plane's inpainting).
class NearestKnown {
 public:
  explicit NearestKnown(const cv::Mat& known) : known_(known) {}
  cv::Point operator()(cv::Point p) {
    if (labels_.empty()) Find();
    return where_[labels_.at<int>(p)];
  }

 private:
  void Find() {
    {
      cv::Mat dist;
      cv::distanceTransform(known_ == 0, dist, labels_, cv::DIST_L2, cv::DIST_MASK_5,
                            cv::DIST_LABEL_PIXEL);
    }
    where_.assign(static_cast<size_t>(cv::countNonZero(known_)) + 1, cv::Point(0, 0));
    for (int y = 0; y < known_.rows; ++y) {
      const uchar* k = known_.ptr<uchar>(y);
      const int* label = labels_.ptr<int>(y);
      for (int x = 0; x < known_.cols; ++x) {
        if (!k[x]) continue;
        if (static_cast<size_t>(label[x]) >= where_.size()) where_.resize(label[x] + 1);
        where_[label[x]] = {x, y};
      }
    }
  }
  cv::Mat known_, labels_;
  std::vector<cv::Point> where_;
};

// Hole parts: the hole cut by lines along `direction` spaced `period` px apart (MMNI split).
cv::Mat SplitHole(const cv::Mat& hole, double direction, double period, int* parts) {
  cv::Mat label(hole.size(), CV_32S, cv::Scalar(-1));
  const double nx = -std::sin(direction), ny = std::cos(direction);  // across the cuts
  int max_band = -1, min_band = 1 << 30;
  for (int y = 0; y < hole.rows; ++y)
    for (int x = 0; x < hole.cols; ++x)
      if (hole.at<uchar>(y, x)) {
        const int band = static_cast<int>(std::floor((x * nx + y * ny) / period + 1e6)) - 1000000;
        label.at<int>(y, x) = band;
        max_band = std::max(max_band, band), min_band = std::min(min_band, band);
      }
  if (max_band < min_band) {
    *parts = 0;
    return label;
  }
  label.setTo(-1, hole == 0);
  cv::Mat shifted = label - min_band;
  shifted.setTo(-1, hole == 0);
  *parts = max_band - min_band + 1;
  return shifted;
}

// Each shift, doubled from the coarser level, moved by up to a pixel to where the known image
// best matches itself (mean SSD over a grid of known pixels): the lattice at this level's
// precision rather than the coarsest level's.
void RefineShifts(const cv::Mat& image, const cv::Mat& known, std::vector<cv::Point>* shifts) {
  const int stride = std::max(2, static_cast<int>(std::sqrt(double(image.total()) / 40000)));
  tbb::parallel_for(size_t(0), shifts->size(), [&](size_t k) {
    cv::Point best = (*shifts)[k];
    double best_cost = 1e300;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const cv::Point s = (*shifts)[k] + cv::Point(dx, dy);
        // Integer sums: exact, so the same as summing in double, and faster.
        int64_t sum = 0;
        int n = 0;
        const int x0 = std::max(0, -s.x), x1 = std::min(image.cols, image.cols - s.x);
        for (int y = std::max(0, -s.y); y < std::min(image.rows, image.rows - s.y); y += stride) {
          const uchar* ka = known.ptr<uchar>(y);
          const uchar* kb = known.ptr<uchar>(y + s.y) + s.x;
          const uchar* a = image.ptr<uchar>(y);
          const uchar* b = image.ptr<uchar>(y + s.y) + 3 * s.x;
          for (int x = x0; x < x1; x += stride) {
            if (!ka[x] || !kb[x]) continue;
            const int e0 = a[3 * x] - b[3 * x], e1 = a[3 * x + 1] - b[3 * x + 1],
                      e2 = a[3 * x + 2] - b[3 * x + 2];
            sum += e0 * e0 + e1 * e1 + e2 * e2;
            ++n;
          }
        }
        if (n > 100 && double(sum) / n < best_cost) best_cost = double(sum) / n, best = s;
      }
    (*shifts)[k] = best;
  });
}

// PatchMatch sweeps on the offset field of one level (`coarsest`: all candidate shifts and a
// wide random search; finer levels: a few candidates and a local search). Bands of rows run in
// parallel, each scanning in order (propagation stays within its band).
void Sweep(Level* level_io, const std::vector<cv::Point>& candidates, bool coarsest, int lev,
           const StructureInpaintOptions& o) {
  Level& level = *level_io;
  const int sweeps = coarsest ? o.coarse_iterations : o.fine_iterations;
  const int step = coarsest ? 1 : 2;  // patch subsampling at the finer levels
  const int rows = level.image.rows;
  const int bands = std::max(1, std::min(16, rows / 32));
  for (int it = 0; it < sweeps * 2; ++it) {
    // Even bands, then odd ones: bands at work together are a band apart (more than a patch),
    // so no band reads pixels another is writing, and the result does not depend on timing.
    const bool forward = (it / 2) % 2 == 0;
    const int parity = it % 2;
    // Source patches lie anywhere, also over hole pixels another band is filling: they are
    // read from the image as it was before this phase.
    const cv::Mat sources = level.image.clone();
    tbb::parallel_for(0, (bands + 1 - parity) / 2, [&](int half_band) {
      const int band = 2 * half_band + parity;
      std::mt19937 brng(o.seed * 7919u + static_cast<unsigned>(lev * 1000 + (it / 2) * 37 + band));
      OffsetField field(&level, o.patch, step, o.coherence, &sources);
      const int y0 = band * rows / bands, y1 = (band + 1) * rows / bands;
      const int dir = forward ? 1 : -1;
      for (int yy = 0; yy < y1 - y0; ++yy) {
        const int y = forward ? y0 + yy : y1 - 1 - yy;
        for (int xx = 0; xx < level.image.cols; ++xx) {
          const int x = forward ? xx : level.image.cols - 1 - xx;
          if (!level.hole.at<uchar>(y, x)) continue;
          const cv::Point p(x, y);
          cv::Point best = field.Get(p);
          double best_cost = field.Cost(p, best, 1e300);
          auto consider = [&](cv::Point c) {
            if (c == best || !field.ValidSource(p, c)) return;
            const double cost = field.Cost(p, c, best_cost);
            if (cost < best_cost) best_cost = cost, best = c;
          };
          // Propagation from the neighbours already visited in this sweep.
          for (const cv::Point q : {cv::Point(x - dir, y), cv::Point(x, y - dir)})
            if (q.x >= 0 && q.y >= y0 && q.x < level.image.cols && q.y < y1 &&
                level.hole.at<uchar>(q))
              consider(field.Get(q));
          // Lattice shifts (a few at random at the finer levels), then random search.
          if (coarsest) {
            for (const cv::Point& c : candidates) consider(c);
          } else if (!candidates.empty()) {
            std::uniform_int_distribution<size_t> pick(0, candidates.size() - 1);
            for (int k = 0; k < 2; ++k) consider(candidates[pick(brng)]);
          }
          for (int r = coarsest ? static_cast<int>(o.coarse_search *
                                                   std::max(level.image.cols, level.image.rows))
                                : 2;
               r >= 1; r /= 2) {
            std::uniform_int_distribution<int> u(-r, r);
            consider(best + cv::Point(u(brng), u(brng)));
          }
          field.Set(p, best);
        }
      }
    });
  }
}

// The pixels the label optimisation moves: every pixel of a hole part enclosed by the known
// image (not touching the image border: the seam energy sees context on all its sides, and a
// globally consistent copy beats the peel's local choices there), and of a part open to the
// border the pixels deeper than `depth` (near the known edge the peel's patch match of the
// context is kept, since on the open side the energy constrains nothing).
cv::Mat LabelledPixels(const cv::Mat& hole, const cv::Mat& dist, double depth) {
  cv::Mat out = dist > depth, part;
  const int n = cv::connectedComponents(hole, part, 8, CV_32S);
  std::vector<bool> open(n, false);  // a part with a pixel on the image border
  for (int x = 0; x < hole.cols; ++x)
    open[part.at<int>(0, x)] = open[part.at<int>(hole.rows - 1, x)] = true;
  for (int y = 0; y < hole.rows; ++y)
    open[part.at<int>(y, 0)] = open[part.at<int>(y, hole.cols - 1)] = true;
  for (int y = 0; y < hole.rows; ++y)
    for (int x = 0; x < hole.cols; ++x) {
      const int l = part.at<int>(y, x);
      if (l > 0 && !open[l]) out.at<uchar>(y, x) = 255;
    }
  return out;
}

}  // namespace

cv::Mat BinaryMask(const cv::Mat& mask) {
  CV_Assert(mask.type() == CV_8UC1);
  for (int y = 0; y < mask.rows; ++y) {
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < mask.cols; ++x)
      if (m[x] != 0 && m[x] != 255) return mask != 0;
  }
  return mask;
}

cv::Mat HoleMask(const cv::Mat& known, const cv::Mat& fill) {
  if (fill.empty()) return known == 0;
  CV_Assert(fill.type() == CV_8UC1 && known.type() == CV_8UC1 && fill.size() == known.size());
  for (int y = 0; y < fill.rows; ++y) {
    const uchar *f = fill.ptr<uchar>(y), *k = known.ptr<uchar>(y);
    for (int x = 0; x < fill.cols; ++x)
      if ((f[x] != 0 && f[x] != 255) || (f[x] && k[x])) return (fill != 0) & (known == 0);
  }
  return fill;
}

cv::Mat InpaintStructure(const cv::Mat& image, const cv::Mat& known_in,
                         const std::vector<double>& directions, const StructureInpaintOptions& o,
                         StructureInpaintReport* report, const cv::Mat& fill) {
  CV_Assert(image.type() == CV_8UC3 && known_in.size() == image.size());
  const cv::Mat known = BinaryMask(known_in);
  const cv::Mat hole0 = HoleMask(known, fill);
  StructureInpaintReport rep;
  rep.hole_pixels = static_cast<size_t>(cv::countNonZero(hole0));
  if (rep.hole_pixels == 0 || cv::countNonZero(known) == 0) {
    if (report) *report = rep;
    return image.clone();
  }
  // Pyramid: level 0 is the finest.
  std::vector<cv::Mat> images = {image}, knowns = {known}, holes = {hole0};
  while (std::max(images.back().cols, images.back().rows) > o.coarse_size &&
         std::min(images.back().cols, images.back().rows) > 2 * o.patch) {
    cv::Mat img, k;
    cv::resize(images.back(), img,
               cv::Size((images.back().cols + 1) / 2, (images.back().rows + 1) / 2), 0, 0,
               cv::INTER_AREA);
    cv::Mat kf;
    knowns.back().convertTo(kf, CV_32F, 1.0 / 255);
    cv::resize(kf, kf, img.size(), 0, 0, cv::INTER_AREA);
    k = kf > 0.999f;
    cv::Mat hf;
    holes.back().convertTo(hf, CV_32F, 1.0 / 255);
    cv::resize(hf, hf, img.size(), 0, 0, cv::INTER_AREA);
    images.push_back(img), knowns.push_back(k), holes.push_back((hf > 0.001f) & (k == 0));
  }
  const int top = static_cast<int>(images.size()) - 1;
  rep.levels = top + 1;

  // Candidate shifts at the coarsest level: dominant offsets and their lattice.
  std::vector<cv::Point> candidates = LatticeOffsets(
      DominantOffsets(images[top], knowns[top], o.offsets), directions, o.lattice_reach);
  for (const cv::Point& c : candidates) rep.offsets.push_back(c * (1 << top));

  Level level = MakeLevel(images[top], knowns[top], holes[top], /*coarsest=*/true);
  // Distance of the coarsest hole's pixels to the known region: the peel's order, and the depth
  // at which the label optimisation takes over.
  cv::Mat dist;
  cv::distanceTransform(level.hole, dist, cv::DIST_L2, cv::DIST_MASK_5);
  {
    // Onion-peel initialisation, part by part (MMNI split), nearest-to-known first.
    const cv::Mat& hole = level.hole;
    cv::Mat parts(hole.size(), CV_32S, cv::Scalar(0));
    rep.parts = 1;
    if (o.split && directions.size() >= 2 && !candidates.empty()) {
      // Bands along the second direction, one repetition period (along the first) wide.
      double period = 0;
      for (const cv::Point& c : candidates) {
        const double along =
            std::abs(c.x * std::cos(directions[0]) + c.y * std::sin(directions[0]));
        const double across =
            std::abs(-c.x * std::sin(directions[0]) + c.y * std::cos(directions[0]));
        if (along > 2 && across < 0.2 * along)
          period = period == 0 ? along : std::min(period, along);
      }
      if (period > 0) parts = SplitHole(hole, directions[1], period, &rep.parts);
    }
    std::vector<std::pair<int, cv::Point>> order;  // (part, pixel)
    std::vector<double> part_distance(std::max(rep.parts, 1), 0.0);
    std::vector<int> part_count(std::max(rep.parts, 1), 0);
    for (int y = 0; y < hole.rows; ++y)
      for (int x = 0; x < hole.cols; ++x)
        if (hole.at<uchar>(y, x)) {
          const int part = std::max(0, parts.at<int>(y, x));
          order.push_back({part, {x, y}});
          part_distance[part] += dist.at<float>(y, x), ++part_count[part];
        }
    // Parts with the most context (smallest mean distance to the known region) first.
    std::vector<int> rank(part_distance.size());
    std::iota(rank.begin(), rank.end(), 0);
    std::sort(rank.begin(), rank.end(), [&](int a, int b) {
      return part_distance[a] / std::max(1, part_count[a]) <
             part_distance[b] / std::max(1, part_count[b]);
    });
    std::vector<int> position(rank.size());
    for (size_t i = 0; i < rank.size(); ++i) position[rank[i]] = static_cast<int>(i);
    std::stable_sort(order.begin(), order.end(), [&](const auto& a, const auto& b) {
      if (position[a.first] != position[b.first]) return position[a.first] < position[b.first];
      return dist.at<float>(a.second) < dist.at<float>(b.second);
    });
    NearestKnown nearest(level.known);
    OffsetField field(&level, o.patch, 1, o.coherence);
    for (const auto& [part, p] : order) {
      std::vector<cv::Point> trial = candidates;
      for (const cv::Point d :
           {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)}) {
        const cv::Point q = p + d;
        if (q.x >= 0 && q.y >= 0 && q.x < hole.cols && q.y < hole.rows &&
            level.filled.at<uchar>(q) && hole.at<uchar>(q))
          trial.push_back(field.Get(q));
      }
      cv::Point best = nearest(p) - p;
      double best_cost = field.Cost(p, best, 1e300);
      for (const cv::Point& c : trial) {
        if (!field.ValidSource(p, c)) continue;
        const double cost = field.Cost(p, c, best_cost);
        if (cost < best_cost) best_cost = cost, best = c;
      }
      field.Set(p, best);
    }
  }

  // PatchMatch sweeps on the offset field at each level, coarse to fine. Bands of rows run in
  // parallel, each scanning in order (propagation stays within its band).
  for (int lev = top; lev >= 0; --lev) {
    if (lev != top) {
      // Upsample the offsets (x2) to the finer level and fill by copying.
      Level fine = MakeLevel(images[lev], knowns[lev], holes[lev], /*coarsest=*/false);
      NearestKnown nearest(fine.known);
      OffsetField field(&fine, o.patch, 1, o.coherence);
      for (int y = 0; y < fine.image.rows; ++y)
        for (int x = 0; x < fine.image.cols; ++x) {
          if (!fine.hole.at<uchar>(y, x)) continue;
          const int py = std::min(y / 2, level.offset.rows - 1),
                    px = std::min(x / 2, level.offset.cols - 1);
          cv::Point o2 = 2 * OffsetAt(level.offset, {px, py});
          const cv::Point p(x, y);
          if (!field.ValidSource(p, o2)) {
            bool found = false;
            for (int j = -1; j <= 1 && !found; ++j)
              for (int i = -1; i <= 1 && !found; ++i)
                if (field.ValidSource(p, o2 + cv::Point(i, j))) o2 += cv::Point(i, j), found = true;
            if (!found) {
              o2 = nearest({x, y}) - cv::Point(x, y);
            }
          }
          field.Set(p, o2);
        }
      level = fine;
      for (cv::Point& c : candidates) c *= 2;
      RefineShifts(level.image, level.known, &candidates);
    }
    if (lev == top && o.label_cycles > 0 && !candidates.empty()) {
      // He and Sun's global step in place of the coarsest level's sweeps: graph cuts on the seam
      // energy over the candidate shifts, for the enclosed hole parts and the pixels of the
      // others deeper than half a lattice period (LabelledPixels).
      // The sweeps' wide random search would break the lattice copies apart again (benchmark
      // structure 0.7235 with them, 0.7262 without).
      double period = 1e30;
      for (const cv::Point& c : candidates) period = std::min(period, std::hypot(c.x, c.y));
      ShiftLabelReport labels;
      OptimizeShiftLabels(level.image, level.known, level.hole, candidates, o.label_cycles,
                          &level.offset, &labels, LabelledPixels(level.hole, dist, 0.5 * period));
      rep.label_energy_before = labels.energy_before, rep.label_energy_after = labels.energy_after;
      OffsetField field(&level, o.patch, 1, o.coherence);
      for (int y = 0; y < level.hole.rows; ++y)
        for (int x = 0; x < level.hole.cols; ++x)
          if (level.hole.at<uchar>(y, x)) field.Set({x, y}, field.Get({x, y}));
    } else {
      Sweep(&level, candidates, lev == top, lev, o);
    }
  }
  cv::Mat out = level.image;
  image.copyTo(out, hole0 == 0);  // everything but the hole exactly as given
  if (report) *report = rep;
  return out;
}

}  // namespace twintex
