#include "twintex/lines/line_detector.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "twintex/core/subpixel.h"

namespace twintex {

std::string ElsedOptions::Check() const {
  if (!(sigma >= 0)) return "ELSED: sigma must be >= 0";
  if (gradient_threshold < 1 || anchor_threshold < 0 || scan_interval < 1)
    return "ELSED: thresholds must be positive";
  if (!(min_length >= 2) || !(pixel_to_line > 0) || max_outliers < 1 || max_jump < 0)
    return "ELSED: bad fitting parameters";
  if (!(validation_threshold >= 0 && validation_threshold <= 1))
    return "ELSED: validation_threshold must be in [0, 1]";
  return {};
}

namespace {

// Incremental total-least-squares line fit over pixel centres.
struct LineFit {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  void Add(const Eigen::Vector2d& p) {
    const double x = p.x(), y = p.y();
    n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y, syy += y * y;
  }
  // Unit normal and offset: normal . p = offset.
  void Line(Eigen::Vector2d* normal, double* offset) const {
    const double mx = sx / n, my = sy / n;
    const double cxx = sxx / n - mx * mx, cxy = sxy / n - mx * my, cyy = syy / n - my * my;
    const double theta = 0.5 * std::atan2(2 * cxy, cxx - cyy);  // direction of largest spread
    *normal = {-std::sin(theta), std::cos(theta)};
    *offset = normal->x() * mx + normal->y() * my;
  }
  double Distance(const Eigen::Vector2d& p) const {
    Eigen::Vector2d nrm;
    double off;
    Line(&nrm, &off);
    return std::abs(nrm.dot(p) - off);
  }
};

class Elsed {
 public:
  Elsed(const cv::Mat& gray, const ElsedOptions& o) : o_(o) {
    cv::Mat smooth;
    if (o.sigma > 0)
      cv::GaussianBlur(gray, smooth, cv::Size(5, 5), o.sigma);
    else
      smooth = gray;
    cv::Sobel(smooth, dx_, CV_16S, 1, 0, 3);
    cv::Sobel(smooth, dy_, CV_16S, 0, 1, 3);
    w_ = gray.cols, h_ = gray.rows;
    used_.assign(size_t(w_) * h_, 0);
  }

  // The gradient as ELSED reads it, from the Sobel responses (kept for the validation) rather
  // than stored beside them: a large plane's projection holds several million pixels. Sobel on
  // 8-bit data reaches 4 x 255 per axis: scaled to the paper's 8-bit range.
  int AxisX(size_t i) const { return std::abs(dx_.ptr<short>()[i]) / 4; }
  int AxisY(size_t i) const { return std::abs(dy_.ptr<short>()[i]) / 4; }
  int Raw(size_t i) const { return AxisX(i) + AxisY(i); }
  int Grad(size_t i) const {
    const int g = Raw(i);
    return g >= o_.gradient_threshold ? g : 0;
  }
  // A horizontal edge has a vertical gradient.
  bool Horizontal(size_t i) const { return AxisY(i) >= AxisX(i); }

  LineSet Run() {
    std::vector<cv::Point> anchors;
    for (int y = 1; y < h_ - 1; y += o_.scan_interval)
      for (int x = 1; x < w_ - 1; x += o_.scan_interval) {
        const int g = Grad(Idx(x, y));
        if (!g) continue;
        const bool hz = Horizontal(Idx(x, y));
        const int g1 = hz ? Grad(Idx(x, y - 1)) : Grad(Idx(x - 1, y));
        int g2 = hz ? Grad(Idx(x, y + 1)) : Grad(Idx(x + 1, y));
        // A step edge on a pixel boundary gives a two-pixel plateau: its first pixel anchors.
        if (g2 == g) {
          const int x2 = hz ? x : x + 2, y2 = hz ? y + 2 : y;
          g2 = x2 < w_ && y2 < h_ ? Grad(Idx(x2, y2)) : 0;
        }
        if (g - g1 >= o_.anchor_threshold && g - g2 >= o_.anchor_threshold)
          anchors.push_back({x, y});
      }
    std::stable_sort(anchors.begin(), anchors.end(), [&](const cv::Point& a, const cv::Point& b) {
      return Grad(Idx(a.x, a.y)) > Grad(Idx(b.x, b.y));
    });
    for (const cv::Point& a : anchors) {
      if (used_[Idx(a.x, a.y)]) continue;
      used_[Idx(a.x, a.y)] = 1;
      // Draw both ways from the anchor; the first walk's pixels are reversed so that a segment
      // through the anchor is fitted in one piece.
      std::vector<cv::Point> first = Walk(a, true), second = Walk(a, false);
      std::vector<cv::Point> chain(first.rbegin(), first.rend());
      chain.push_back(a);
      chain.insert(chain.end(), second.begin(), second.end());
      used_[Idx(a.x, a.y)] = 1;
      Segment(chain);
    }
    return std::move(segments_);
  }

 private:
  size_t Idx(int x, int y) const { return size_t(y) * w_ + x; }
  bool Inside(int x, int y) const { return x >= 1 && y >= 1 && x < w_ - 1 && y < h_ - 1; }

  // Edge drawing (ED's smart routing) from `start`, marking pixels used. `forward`: right for a
  // horizontal edge, down for a vertical one. Jumps over gaps of up to max_jump pixels along
  // the chain's recent direction.
  std::vector<cv::Point> Walk(cv::Point p, bool forward) {
    std::vector<cv::Point> out;
    int sx = 0, sy = 0;  // last step
    const bool hz0 = Horizontal(Idx(p.x, p.y));
    if (hz0)
      sx = forward ? 1 : -1;
    else
      sy = forward ? 1 : -1;
    for (int guard = 0; guard < w_ * h_; ++guard) {
      const bool hz = Horizontal(Idx(p.x, p.y));
      // Candidate neighbours: the three ahead along the walking axis.
      cv::Point cand[3];
      if (hz) {
        const int dir = sx != 0 ? sx : (Gradient(p.x + 1, p.y) >= Gradient(p.x - 1, p.y) ? 1 : -1);
        for (int k = 0; k < 3; ++k) cand[k] = {p.x + dir, p.y + k - 1};
      } else {
        const int dir = sy != 0 ? sy : (Gradient(p.x, p.y + 1) >= Gradient(p.x, p.y - 1) ? 1 : -1);
        for (int k = 0; k < 3; ++k) cand[k] = {p.x + k - 1, p.y + dir};
      }
      int best = -1, best_g = 0;
      for (int k = 0; k < 3; ++k) {
        const cv::Point& c = cand[k];
        if (!Inside(c.x, c.y) || used_[Idx(c.x, c.y)]) continue;
        const int g = Grad(Idx(c.x, c.y)) + (k == 1 ? 1 : 0);  // ties: straight on
        if (g > best_g) best_g = g, best = k;
      }
      cv::Point next;
      if (best >= 0 && Grad(Idx(cand[best].x, cand[best].y)) > 0) {
        next = cand[best];
      } else if (!Jump(out, p, &next)) {
        break;
      }
      sx = next.x - p.x, sy = next.y - p.y;
      if (std::abs(sx) > 1 || std::abs(sy) > 1) sx = (sx > 0) - (sx < 0), sy = (sy > 0) - (sy < 0);
      p = next;
      used_[Idx(p.x, p.y)] = 1;
      // The other pixel of a two-pixel-wide ridge is the same edge.
      const bool hzp = Horizontal(Idx(p.x, p.y));
      for (int side : {-1, 1}) {
        const int ax = hzp ? p.x : p.x + side, ay = hzp ? p.y + side : p.y;
        if (Inside(ax, ay) && Raw(Idx(ax, ay)) == Raw(Idx(p.x, p.y))) used_[Idx(ax, ay)] = 1;
      }
      out.push_back(p);
    }
    return out;
  }

  int Gradient(int x, int y) const {
    return Inside(x, y) && !used_[Idx(x, y)] ? Grad(Idx(x, y)) : 0;
  }

  // ELSED's jump: continue the chain's direction (from its last 10 pixels) over a gap.
  bool Jump(const std::vector<cv::Point>& chain, const cv::Point& p, cv::Point* next) const {
    if (o_.max_jump <= 0 || chain.size() < 10) return false;
    const cv::Point q = chain[chain.size() - 10];
    const double ddx = p.x - q.x, ddy = p.y - q.y, len = std::hypot(ddx, ddy);
    if (len < 1) return false;
    for (int k = 2; k <= o_.max_jump + 1; ++k) {
      const int x = static_cast<int>(std::lround(p.x + ddx / len * k));
      const int y = static_cast<int>(std::lround(p.y + ddy / len * k));
      for (int e = -1; e <= 1; ++e) {  // one pixel of slack across the direction
        const int xx = std::abs(ddx) >= std::abs(ddy) ? x : x + e,
                  yy = std::abs(ddx) >= std::abs(ddy) ? y + e : y;
        if (Inside(xx, yy) && !used_[Idx(xx, yy)] && Grad(Idx(xx, yy)) > 0 &&
            Horizontal(Idx(xx, yy)) == Horizontal(Idx(p.x, p.y))) {
          *next = {xx, yy};
          return true;
        }
      }
    }
    return false;
  }

  // Fits segments along the chain as it is drawn: a pixel joins the current segment when it is
  // within pixel_to_line of its fit; max_outliers consecutive outliers end the segment and the
  // next one starts at the first outlier.
  // Sub-pixel edge position: a parabola through the gradient magnitudes across the edge.
  Eigen::Vector2d Refined(const cv::Point& p) const {
    const bool hz = Horizontal(Idx(p.x, p.y));
    const int ax = hz ? 0 : 1, ay = hz ? 1 : 0;
    const double g0 = Raw(Idx(p.x - ax, p.y - ay)), g1 = Raw(Idx(p.x, p.y)),
                 g2 = Raw(Idx(p.x + ax, p.y + ay));
    const double off = ParabolaPeakOffset(g0, g1, g2);
    return {p.x + off * ax, p.y + off * ay};
  }

  void Segment(const std::vector<cv::Point>& chain_pixels) {
    std::vector<Eigen::Vector2d> chain;
    for (const cv::Point& p : chain_pixels) chain.push_back(Refined(p));
    size_t start = 0;
    while (start < chain.size()) {
      LineFit fit;
      size_t last_inlier = start, i = start, outliers = 0;
      for (; i < chain.size(); ++i) {
        if (fit.n >= 8 && fit.Distance(chain[i]) > o_.pixel_to_line) {
          if (++outliers >= size_t(o_.max_outliers)) break;
          continue;
        }
        outliers = 0;
        fit.Add(chain[i]);
        last_inlier = i;
      }
      Emit(chain, start, last_inlier, fit);
      start = outliers >= size_t(o_.max_outliers) ? last_inlier + 1 : chain.size();
    }
  }

  void Emit(const std::vector<Eigen::Vector2d>& chain, size_t first, size_t last,
            const LineFit& fit) {
    if (fit.n < 2) return;
    Eigen::Vector2d nrm;
    double off;
    fit.Line(&nrm, &off);
    auto project = [&](const Eigen::Vector2d& q) {
      return Eigen::Vector2d(q - (nrm.dot(q) - off) * nrm);
    };
    LineSegment s{project(chain[first]), project(chain[last])};
    if (s.Length() < o_.min_length) return;
    // Validation: the gradient of pixels along the segment must be across it.
    const Eigen::Vector2d n = s.Normal();
    const int samples = static_cast<int>(s.Length());
    int bad = 0, total = 0;
    for (int k = 0; k <= samples; ++k) {
      const Eigen::Vector2d q = s.At(double(k) / std::max(1, samples));
      const int x = static_cast<int>(std::lround(q.x())), y = static_cast<int>(std::lround(q.y()));
      if (!Inside(x, y)) continue;
      const double gx = dx_.at<short>(y, x), gy = dy_.at<short>(y, x), g = std::hypot(gx, gy);
      ++total;
      if (g < 1e-9 || std::abs(gx * n.x() + gy * n.y()) / g < std::cos(M_PI / 8)) ++bad;
    }
    if (total == 0 || double(bad) / total > o_.validation_threshold) return;
    s.a += Eigen::Vector2d(0.5, 0.5);  // pixel index -> continuous coordinates
    s.b += Eigen::Vector2d(0.5, 0.5);
    segments_.push_back(s);
  }

  ElsedOptions o_;
  cv::Mat dx_, dy_;
  int w_ = 0, h_ = 0;
  std::vector<uint8_t> used_;
  LineSet segments_;
};

}  // namespace

LineSet DetectElsed(const cv::Mat& gray, const ElsedOptions& options) {
  if (gray.type() != CV_8UC1) throw std::invalid_argument("DetectElsed needs an 8-bit grey image");
  if (gray.cols < 3 || gray.rows < 3) return {};
  return Elsed(gray, options).Run();
}

LineSet DetectLsd(const cv::Mat& gray) {
  if (gray.type() != CV_8UC1) throw std::invalid_argument("DetectLsd needs an 8-bit grey image");
  cv::Ptr<cv::LineSegmentDetector> lsd = cv::createLineSegmentDetector(cv::LSD_REFINE_STD);
  std::vector<cv::Vec4f> raw;
  lsd->detect(gray, raw);
  LineSet out;
  out.reserve(raw.size());
  // LSD reports pixel-index coordinates (centre at integers).
  for (const cv::Vec4f& l : raw)
    out.push_back({{l[0] + 0.5, l[1] + 0.5}, {l[2] + 0.5, l[3] + 0.5}});
  return out;
}

LineDetector ParseLineDetector(const std::string& name) {
  if (name == "elsed") return LineDetector::kElsed;
  if (name == "lsd") return LineDetector::kLsd;
  throw std::invalid_argument("lines.detector must be elsed or lsd, not '" + name + "'");
}

std::string ToString(LineDetector detector) {
  return detector == LineDetector::kLsd ? "lsd" : "elsed";
}

LineSet DetectSegments(const cv::Mat& gray, LineDetector detector, const ElsedOptions& elsed) {
  return detector == LineDetector::kElsed ? DetectElsed(gray, elsed) : DetectLsd(gray);
}

}  // namespace twintex
