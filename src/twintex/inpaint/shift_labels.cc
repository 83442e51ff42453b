#include "twintex/inpaint/shift_labels.h"

#include <maxflow/graph.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

constexpr double kIncomparable = 3 * 255.0 * 255.0;  // a pair term whose sources are not known

class SeamCost {
 public:
  SeamCost(const cv::Mat& image, const cv::Mat& known) : image_(image), known_(known) {}

  bool Known(cv::Point x) const {
    return x.x >= 0 && x.y >= 0 && x.x < known_.cols && x.y < known_.rows && known_.at<uchar>(x);
  }
  // |I(x + a) - I(x + b)|^2; nothing where one side is the hole pixel x itself (a known
  // pixel's shift 0 met at a hole pixel: only the known side can be compared).
  double Term(cv::Point x, cv::Point a, cv::Point b) const {
    const cv::Point u = x + a, v = x + b;
    if ((a == cv::Point() || b == cv::Point()) && !Known(x)) return 0;
    if (!Known(u) || !Known(v)) return kIncomparable;
    const cv::Vec3b& cu = image_.at<cv::Vec3b>(u);
    const cv::Vec3b& cv_ = image_.at<cv::Vec3b>(v);
    double s = 0;
    for (int c = 0; c < 3; ++c) s += (double(cu[c]) - cv_[c]) * (double(cu[c]) - cv_[c]);
    return s;
  }
  double Pair(cv::Point p, cv::Point q, cv::Point sp, cv::Point sq) const {
    return sp == sq ? 0.0 : Term(p, sp, sq) + Term(q, sp, sq);
  }

 private:
  const cv::Mat& image_;
  const cv::Mat& known_;
};

cv::Point ShiftOf(const cv::Mat& hole, const cv::Mat& offsets, cv::Point p) {
  if (!hole.at<uchar>(p)) return {0, 0};
  const cv::Vec2i v = offsets.at<cv::Vec2i>(p);
  return {v[0], v[1]};
}

// The hole's bounding box grown by one pixel (the pairs with a hole pixel lie in it).
cv::Rect PairRegion(const cv::Mat& hole) {
  cv::Rect r = cv::boundingRect(hole);
  r.x -= 1, r.y -= 1, r.width += 2, r.height += 2;
  return r & cv::Rect(0, 0, hole.cols, hole.rows);
}

// Calls f(p, q) for every right/down neighbour pair in `region` with a hole pixel.
template <typename F>
void ForEachPair(const cv::Mat& hole, const cv::Rect& region, F f) {
  for (int y = region.y; y < region.br().y; ++y)
    for (int x = region.x; x < region.br().x; ++x) {
      const cv::Point p(x, y);
      for (const cv::Point q : {cv::Point(x + 1, y), cv::Point(x, y + 1)}) {
        if (q.x >= region.br().x || q.y >= region.br().y) continue;
        if (hole.at<uchar>(p) || hole.at<uchar>(q)) f(p, q);
      }
    }
}

}  // namespace

double ShiftLabelEnergy(const cv::Mat& image, const cv::Mat& known, const cv::Mat& hole,
                        const cv::Mat& offsets) {
  const SeamCost cost(image, known);
  double e = 0;
  if (cv::countNonZero(hole) == 0) return 0;
  ForEachPair(hole, PairRegion(hole), [&](cv::Point p, cv::Point q) {
    e += cost.Pair(p, q, ShiftOf(hole, offsets, p), ShiftOf(hole, offsets, q));
  });
  return e;
}

void OptimizeShiftLabels(const cv::Mat& image, const cv::Mat& known_in, const cv::Mat& hole_in,
                         const std::vector<cv::Point>& shifts, int cycles, cv::Mat* offsets_io,
                         ShiftLabelReport* report, const cv::Mat& movable_in) {
  CV_Assert(image.type() == CV_8UC3 && offsets_io->type() == CV_32SC2);
  const cv::Mat known = known_in != 0, hole = (hole_in != 0) & (known == 0);
  cv::Mat& offsets = *offsets_io;
  ShiftLabelReport rep;
  if (cv::countNonZero(hole) == 0 || shifts.empty()) {
    if (report) *report = rep;
    return;
  }
  const SeamCost cost(image, known);
  const cv::Rect region = PairRegion(hole);
  const cv::Mat movable = movable_in.empty() ? hole : cv::Mat(hole & (movable_in != 0));
  double energy = ShiftLabelEnergy(image, known, hole, offsets);
  rep.energy_before = energy;
  using Graph = maxflow::Graph<double, double, double>;
  cv::Mat var(image.size(), CV_32S, cv::Scalar(-1));
  for (int cycle = 0; cycle < cycles; ++cycle) {
    bool improved = false;
    for (const cv::Point& alpha : shifts) {
      // Variables: movable pixels that may take alpha (its source known) and do not have it yet.
      var.setTo(-1);
      int n = 0;
      for (int y = region.y; y < region.br().y; ++y)
        for (int x = region.x; x < region.br().x; ++x) {
          const cv::Point p(x, y);
          if (movable.at<uchar>(p) && cost.Known(p + alpha) && ShiftOf(hole, offsets, p) != alpha)
            var.at<int>(p) = n++;
        }
      if (n == 0) continue;
      // Binary problem: x = 0 keeps the shift (source side), x = 1 takes alpha (sink side).
      std::vector<double> keep(n, 0.0), take(n, 0.0);
      Graph g(n, 2 * n);
      g.add_node(n);
      ForEachPair(hole, region, [&](cv::Point p, cv::Point q) {
        const int vp = var.at<int>(p), vq = var.at<int>(q);
        if (vp < 0 && vq < 0) return;
        const cv::Point sp = ShiftOf(hole, offsets, p), sq = ShiftOf(hole, offsets, q);
        if (vp >= 0 && vq >= 0) {
          double e00 = cost.Pair(p, q, sp, sq);
          const double e01 = cost.Pair(p, q, sp, alpha), e10 = cost.Pair(p, q, alpha, sq);
          e00 = std::min(e00, e01 + e10);  // truncation: E11 = 0 <= ... keeps it submodular
          // E = e00 + (e10 - e00) x_p - e10 x_q + (e01 + e10 - e00) (1 - x_p) x_q
          keep[vp] += e00, take[vp] += e10;
          take[vq] -= e10;
          g.add_edge(vp, vq, e01 + e10 - e00, 0);
        } else if (vp >= 0) {
          keep[vp] += cost.Pair(p, q, sp, sq), take[vp] += cost.Pair(p, q, alpha, sq);
        } else {
          keep[vq] += cost.Pair(p, q, sp, sq), take[vq] += cost.Pair(p, q, sp, alpha);
        }
      });
      for (int i = 0; i < n; ++i) {
        const double m = std::min(keep[i], take[i]);
        g.add_tweights(i, take[i] - m, keep[i] - m);  // sink side pays `take`, source side `keep`
      }
      g.maxflow();
      cv::Mat trial = offsets.clone();
      int changed = 0;
      for (int y = region.y; y < region.br().y; ++y)
        for (int x = region.x; x < region.br().x; ++x) {
          const int v = var.at<int>(y, x);
          if (v >= 0 && g.what_segment(v) == Graph::SINK)
            trial.at<cv::Vec2i>(y, x) = cv::Vec2i(alpha.x, alpha.y), ++changed;
        }
      if (changed == 0) continue;
      const double e = ShiftLabelEnergy(image, known, hole, trial);
      if (e < energy) {
        energy = e, offsets = trial, improved = true, ++rep.moves;
      }
    }
    if (!improved) break;
  }
  rep.energy_after = energy;
  if (report) *report = rep;
}

}  // namespace twintex
