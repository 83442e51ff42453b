#include "twintex/stitch/edge_registration.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "twintex/core/subpixel.h"

namespace twintex {

std::string EdgeRegistrationOptions::Check() const {
  if (!(max_shift > 0) || !(max_rotation_deg >= 0) || !(rotation_step_deg > 0) ||
      !(sample_step > 0))
    return "registration: max_shift, rotation_step_deg and sample_step must be positive";
  if (min_samples < 2) return "registration.min_samples must be >= 2";
  if (!(min_contrast >= 0)) return "registration.min_contrast must be >= 0";
  if (!(shift_prior >= 0)) return "registration.shift_prior must be >= 0";
  if (!(single_edge_max_shift >= 0)) return "registration.single_edge_max_shift must be >= 0";
  return {};
}

namespace {

// Gaussian (sigma 1 px), then Sobel / 8. The smoothed image is released before the caller makes
// the magnitude: 12 bytes a pixel at most, not 16 (a large plane's projection holds several
// million).
void SmoothedGradient(const cv::Mat& gray, cv::Mat* gx, cv::Mat* gy) {
  cv::Mat smooth;
  gray.convertTo(smooth, CV_32F);
  cv::GaussianBlur(smooth, smooth, cv::Size(0, 0), 1.0);
  cv::Sobel(smooth, *gx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(smooth, *gy, CV_32F, 0, 1, 3, 1.0 / 8);
}

// Calls take(rows, gx, gy) for each band of `rect`'s rows (in parallel), gx and gy the values of
// ComputeEdgeGradient(gray) over that band of `rect`, made with the filters' reach around it.
template <typename Take>
void ForGradientBands(const cv::Mat& gray, const cv::Rect& rect, const Take& take) {
  // SmoothedGradient's reach: the Gaussian's on a float image (sigma 1: a 9-tap kernel) plus the
  // Sobel's, plus one: beyond it a band's own border handling does not reach the rows it keeps.
  constexpr int kReach = 4 + 1 + 1, kBand = 128;
  const cv::Rect image(0, 0, gray.cols, gray.rows);
  CV_Assert((rect & image) == rect);
  tbb::parallel_for(0, (rect.height + kBand - 1) / kBand, [&](int b) {
    const int y0 = rect.y + b * kBand, y1 = std::min(rect.y + rect.height, y0 + kBand);
    const cv::Rect part =
        cv::Rect(rect.x - kReach, y0 - kReach, rect.width + 2 * kReach, y1 - y0 + 2 * kReach) &
        image;
    cv::Mat gx, gy;
    SmoothedGradient(gray(part), &gx, &gy);
    const cv::Rect kept(rect.x - part.x, y0 - part.y, rect.width, y1 - y0);
    take(cv::Range(y0 - rect.y, y1 - rect.y), gx(kept), gy(kept));
  });
}

}  // namespace

EdgeGradient ComputeEdgeGradient(const cv::Mat& gray, const cv::Mat& inside) {
  EdgeGradient g;
  SmoothedGradient(gray, &g.gx, &g.gy);
  cv::Mat magnitude;
  cv::magnitude(g.gx, g.gy, magnitude);
  g.mean = std::max(1e-3, inside.empty() ? cv::mean(magnitude)[0] : cv::mean(magnitude, inside)[0]);
  return g;
}

cv::Mat EdgeMagnitude(const cv::Mat& gray, const cv::Rect& rect) {
  cv::Mat out(rect.size(), CV_32F);
  ForGradientBands(gray, rect, [&](const cv::Range& rows, const cv::Mat& gx, const cv::Mat& gy) {
    cv::Mat magnitude = out.rowRange(rows);
    cv::magnitude(gx, gy, magnitude);
  });
  return out;
}

double MeanEdgeMagnitude(const cv::Mat& gray, const cv::Mat& inside) {
  // Summed in the image's row order, as cv::mean sums (the same value to the bit), a block of
  // rows at a time.
  constexpr int kBlock = 512;
  double sum = 0;
  size_t count = 0;
  for (int y0 = 0; y0 < gray.rows; y0 += kBlock) {
    const int y1 = std::min(gray.rows, y0 + kBlock);
    const cv::Mat magnitude = EdgeMagnitude(gray, cv::Rect(0, y0, gray.cols, y1 - y0));
    for (int y = y0; y < y1; ++y) {
      const float* m = magnitude.ptr<float>(y - y0);
      const uchar* in = inside.empty() ? nullptr : inside.ptr<uchar>(y);
      for (int x = 0; x < gray.cols; ++x)
        if (!in || in[x]) sum += m[x], ++count;
    }
  }
  return std::max(1e-3, sum * (count ? 1. / count : 0));
}

namespace {

constexpr int kSeenDistance = 3;  // px from B_i to a texel where the plane is visible

struct Sample {
  Eigen::Vector2d q, normal;  // on B_i (texel frame), unit normal of its edge
  int edge = 0;               // index into the boundary's edges
  int window = 0;             // into the gradient's windows that holds its search
};

// The gradient over a rectangle of the image: the registration reads it only within its search
// reach of B_i's samples, so a large plane's is made there alone (a few bytes a texel of a band
// along B_i, not 16 over the whole projection).
struct GradientWindow {
  cv::Rect rect;
  cv::Mat gx, gy;  // CV_32F, rect's size
};

// The gradient the samples read: the image's size (the bounds every lookup is held to), its
// windows, the mean magnitude over where the projection holds photo pixels.
struct SampledGradient {
  cv::Size size;
  std::vector<GradientWindow> windows;
  double mean = 0;
};

// The motion p = R(φ)(q - c) + c + u of B_i's samples into the projection.
struct Motion {
  double phi = 0;
  Eigen::Vector2d u = Eigen::Vector2d::Zero();
};

// Per edge, the mean |∇I · n| over its samples moved by a motion (bilinear lookups); samples
// moved outside the image count as no edge.
class EdgeMeans {
 public:
  EdgeMeans(const SampledGradient& g, const std::vector<Sample>& samples, int edges,
            const Eigen::Vector2d& c)
      : g_(g), samples_(samples), c_(c), counts_(edges, 0) {
    for (const Sample& s : samples_) ++counts_[s.edge];
  }
  const std::vector<int>& counts() const { return counts_; }

  std::vector<double> operator()(const Motion& m) const {
    const double cs = std::cos(m.phi), sn = std::sin(m.phi);
    std::vector<double> sums(counts_.size(), 0.0);
    for (const Sample& s : samples_) {
      const Eigen::Vector2d d = s.q - c_;
      // Continuous coordinates (pixel centres at +0.5) to OpenCV indices.
      const double x = cs * d.x() - sn * d.y() + c_.x() + m.u.x() - 0.5;
      const double y = sn * d.x() + cs * d.y() + c_.y() + m.u.y() - 0.5;
      if (!(x >= 0 && y >= 0 && x < g_.size.width - 1 && y < g_.size.height - 1)) continue;
      const double nx = cs * s.normal.x() - sn * s.normal.y(),
                   ny = sn * s.normal.x() + cs * s.normal.y();
      const GradientWindow& w = g_.windows[s.window];
      const cv::Point o = w.rect.tl();
      sums[s.edge] += std::abs(BilinearAt(w.gx, o, x, y) * nx + BilinearAt(w.gy, o, x, y) * ny);
    }
    for (size_t e = 0; e < sums.size(); ++e) sums[e] = counts_[e] ? sums[e] / counts_[e] : 0;
    return sums;
  }

 private:
  const SampledGradient& g_;
  const std::vector<Sample>& samples_;
  Eigen::Vector2d c_;
  std::vector<int> counts_;
};

// The score of per-edge means over the `active` edges: Σ_e w_e log(1 + m_e / s0), w_e the edge's
// share of the active samples. The logarithm makes every edge count: moving one edge onto a
// strong window line does not pay for leaving another's true edge.
double Score(const std::vector<double>& means, const std::vector<int>& counts,
             const std::vector<bool>& active, double s0) {
  double score = 0, n = 0;
  for (size_t e = 0; e < means.size(); ++e)
    if (active[e] && counts[e]) score += counts[e] * std::log1p(means[e] / s0), n += counts[e];
  return n ? score / n : 0;
}

// The coarse search space, every rotation step x every integer shift, with the per-edge means
// at each (nearest-pixel lookups, every other sample: 3 px apart by default), so that a search
// over a subset of the edges costs no lookups.
struct CoarseTable {
  int n_phi = 0, r = 0, edges = 0;
  double max_phi = 0, step = 0;
  std::vector<float> means;  // ((k * n + dy + r) * n + dx + r) * edges + e, n = 2r + 1
  int n() const { return 2 * r + 1; }
  const float* At(int k, int dy, int dx) const {
    return &means[((size_t(k) * n() + dy + r) * n() + dx + r) * edges];
  }
  double Phi(int k) const { return -max_phi + k * step; }
};

constexpr size_t kCoarseStride = 2;

CoarseTable BuildCoarseTable(const SampledGradient& g, const std::vector<Sample>& samples,
                             int edges, const Eigen::Vector2d& c,
                             const EdgeRegistrationOptions& o) {
  std::vector<int> counts(edges, 0);
  for (size_t i = 0; i < samples.size(); i += kCoarseStride) ++counts[samples[i].edge];
  CoarseTable t;
  t.r = static_cast<int>(std::ceil(o.max_shift));
  t.edges = edges;
  t.max_phi = o.max_rotation_deg * M_PI / 180;
  t.step = o.rotation_step_deg * M_PI / 180;
  t.n_phi = static_cast<int>(std::floor(2 * t.max_phi / t.step + 1e-9)) + 1;
  const int n = t.n();
  t.means.assign(size_t(t.n_phi) * n * n * edges, 0.f);
  // Per rotation, each sample's nearest pixel and rotated normal; integer shifts just add.
  struct Rotated {
    int x, y;
    float nx, ny;
  };
  std::vector<std::vector<Rotated>> rotated(t.n_phi);
  for (int k = 0; k < t.n_phi; ++k) {
    const double cs = std::cos(t.Phi(k)), sn = std::sin(t.Phi(k));
    for (size_t i = 0; i < samples.size(); i += kCoarseStride) {
      const Sample& s = samples[i];
      const Eigen::Vector2d d = s.q - c;
      rotated[k].push_back({static_cast<int>(std::lround(cs * d.x() - sn * d.y() + c.x() - 0.5)),
                            static_cast<int>(std::lround(sn * d.x() + cs * d.y() + c.y() - 0.5)),
                            float(cs * s.normal.x() - sn * s.normal.y()),
                            float(sn * s.normal.x() + cs * s.normal.y())});
    }
  }
  // One table row (rotation k, shift dy) at a time; per sample, all dx along one image row, so
  // that the reads are contiguous.
  tbb::parallel_for(0, t.n_phi * n, [&](int row) {
    const int k = row / n, dy = row % n - t.r;
    std::vector<float> sums(size_t(edges) * n, 0.f);  // [edge][dx]
    for (size_t i = 0; i < rotated[k].size(); ++i) {
      const Rotated& p = rotated[k][i];
      const int y = p.y + dy;
      if (y < 0 || y >= g.size.height) continue;
      const int lo = std::max(-t.r, -p.x), hi = std::min(t.r, g.size.width - 1 - p.x);
      const Sample& s = samples[i * kCoarseStride];
      const GradientWindow& w = g.windows[s.window];
      const float* gxr = w.gx.ptr<float>(y - w.rect.y) + (p.x - w.rect.x);
      const float* gyr = w.gy.ptr<float>(y - w.rect.y) + (p.x - w.rect.x);
      float* acc = sums.data() + size_t(s.edge) * n + t.r;
      for (int dx = lo; dx <= hi; ++dx) acc[dx] += std::abs(gxr[dx] * p.nx + gyr[dx] * p.ny);
    }
    for (int dx = -t.r; dx <= t.r; ++dx) {
      float* cell = const_cast<float*>(t.At(k, dy, dx));
      for (int e = 0; e < edges; ++e)
        cell[e] = counts[e] ? sums[size_t(e) * n + dx + t.r] / counts[e] : 0.f;
    }
  });
  return t;
}

// The best motion using the `active` edges: the coarse table (2D) or a line search across the
// one direction seen (1D), with the shift prior; then refinement without the prior (it would
// pull the edge off its peak): quarter rotation steps at integer shifts around the best, and a
// parabola through the scores at -1, 0, +1 px along each determined axis (a blurred step's
// gradient peaks between pixels, where a finer bilinear grid is flat).
EdgeRegistration Search(const std::vector<Sample>& samples, const std::vector<bool>& active,
                        const EdgeMeans& means, const CoarseTable& table, double s0,
                        const EdgeRegistrationOptions& o, const Eigen::Vector2d& c,
                        Motion* motion) {
  EdgeRegistration out;
  Eigen::Matrix2d structure = Eigen::Matrix2d::Zero();
  for (const Sample& s : samples)
    if (active[s.edge]) structure += s.normal * s.normal.transpose(), ++out.samples;
  if (out.samples < static_cast<size_t>(o.min_samples)) return out;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(structure);
  // Both shift components are determined when B_i is seen along two directions.
  const bool two_d = eig.eigenvalues()(0) >= 0.5 * o.min_samples;
  if (!two_d && eig.eigenvalues()(1) < o.min_samples) return out;
  const std::vector<int>& counts = means.counts();
  auto score = [&](const Motion& m) { return Score(means(m), counts, active, s0); };
  const double prior = o.shift_prior / (o.max_shift * o.max_shift);
  Motion best;
  double best_value = -1e300;
  const Eigen::Vector2d across = eig.eigenvectors().col(1);  // the determined direction in 1D
  if (two_d) {
    std::vector<double> m(table.edges);
    for (int k = 0; k < table.n_phi; ++k)
      for (int dy = -table.r; dy <= table.r; ++dy)
        for (int dx = -table.r; dx <= table.r; ++dx) {
          const float* cell = table.At(k, dy, dx);
          std::copy(cell, cell + table.edges, m.begin());
          const double v = Score(m, counts, active, s0) - prior * (dx * dx + dy * dy);
          if (v > best_value) best_value = v, best = {table.Phi(k), Eigen::Vector2d(dx, dy)};
        }
  } else {
    for (int k = -table.r; k <= table.r; ++k) {
      const Motion m{0, across * k};
      const double v = score(m) - prior * k * k;
      if (v > best_value) best_value = v, best = m;
    }
  }
  const Motion coarse = best;
  best_value = score(coarse);
  const int na = two_d ? 4 : 0, nu = two_d ? 1 : 0;
  for (int a = -na; a <= na; ++a)
    for (int j = -nu; j <= nu; ++j)
      for (int i = -nu; i <= nu; ++i) {
        const Motion m{coarse.phi + a * table.step / 4, coarse.u + Eigen::Vector2d(i, j)};
        const double v = score(m);
        if (v > best_value) best_value = v, best = m;
      }
  std::vector<Eigen::Vector2d> axes;
  if (two_d)
    axes = {Eigen::Vector2d::UnitX(), Eigen::Vector2d::UnitY()};
  else
    axes = {across};
  Eigen::Vector2d refined = best.u;
  for (const Eigen::Vector2d& e : axes) {
    const double sm = score({best.phi, best.u - e}), sp = score({best.phi, best.u + e});
    refined += e * ParabolaPeakOffset(sm, best_value, sp);
  }
  best.u = refined;
  // S: B_i frame -> projection, q -> R(q - c) + c + u; the registration is its inverse.
  Rigid2 S;
  S.R << std::cos(best.phi), -std::sin(best.phi), std::sin(best.phi), std::cos(best.phi);
  S.t = c - S.R * c + best.u;
  out.transform = S.Inverse();
  out.determined = true;
  out.dof = two_d ? 3 : 1;
  out.score = score(best);
  out.score_identity = score(Motion{});
  *motion = best;
  return out;
}

// Samples of B_i whose whole search window lies inside the photo (the frame's own edge is
// strong), next to texels where the plane itself is visible.
std::vector<Sample> BoundarySamples(const cv::Mat& inside, const cv::Mat& visible,
                                    const std::vector<BoundaryEdge>& boundary,
                                    const EdgeRegistrationOptions& o) {
  const int r = static_cast<int>(std::ceil(o.max_shift));
  cv::Mat safe, seen;
  cv::erode(inside, safe,
            cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * (r + 4) + 1, 2 * (r + 4) + 1)));
  cv::dilate(visible, seen,
             cv::getStructuringElement(cv::MORPH_RECT,
                                       cv::Size(2 * kSeenDistance + 1, 2 * kSeenDistance + 1)));
  safe &= seen;
  std::vector<Sample> samples;
  const int edges = static_cast<int>(boundary.size());
  for (int i = 0; i < edges; ++i) {
    const LineSegment& e = boundary[i].segment;
    const double length = e.Length();
    if (length < 1e-9) continue;
    const Eigen::Vector2d dir = (e.b - e.a) / length, normal(-dir.y(), dir.x());
    const int n = static_cast<int>(length / o.sample_step);
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d q = e.At((k + 0.5) / n);
      const int x = static_cast<int>(q.x()), y = static_cast<int>(q.y());
      if (x < 0 || y < 0 || x >= safe.cols || y >= safe.rows || !safe.at<uchar>(y, x)) continue;
      samples.push_back({q, normal, i});
    }
  }
  return samples;
}

Eigen::Vector2d Centroid(const std::vector<Sample>& samples) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const Sample& s : samples) c += s.q;
  return c / static_cast<double>(samples.size());
}

// The gradient of `gray` where the search reads it: around each run of an edge's samples, as
// far as a sample moves (every rotation about `c` and shift the search tries, and the bilinear
// lookup's neighbour). Where those windows would hold more than the image, one window holds it
// whole. The values are ComputeEdgeGradient's to the bit.
SampledGradient GradientAroundSamples(const cv::Mat& gray, const cv::Mat& inside,
                                      const Eigen::Vector2d& c, const EdgeRegistrationOptions& o,
                                      std::vector<Sample>* samples) {
  constexpr double kRunLength = 256;  // px of an edge per window
  const double turn = (o.max_rotation_deg + o.rotation_step_deg) * M_PI / 180;
  const int r = static_cast<int>(std::ceil(o.max_shift));
  const cv::Rect image(0, 0, gray.cols, gray.rows);
  std::vector<cv::Rect> rects;
  int edge = -1;
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  for (Sample& s : *samples) {
    if (s.edge != edge || (s.q - start).norm() > kRunLength)
      rects.emplace_back(), edge = s.edge, start = s.q;
    // The refinement's shifts reach 2 px past the coarse search's, the lookup 1 px further.
    const int reach = static_cast<int>(std::ceil((s.q - c).norm() * turn)) + r + 4;
    const int x = static_cast<int>(std::floor(s.q.x() - 0.5)),
              y = static_cast<int>(std::floor(s.q.y() - 0.5));
    const cv::Rect square(x - reach, y - reach, 2 * reach + 2, 2 * reach + 2);
    rects.back() = rects.back().empty() ? square : rects.back() | square;
    s.window = static_cast<int>(rects.size()) - 1;
  }
  double area = 0;
  for (cv::Rect& rect : rects) rect &= image, area += rect.area();
  if (area >= image.area()) {
    rects = {image};
    for (Sample& s : *samples) s.window = 0;
  }
  SampledGradient g;
  g.size = gray.size();
  g.windows.resize(rects.size());
  tbb::parallel_for(size_t(0), rects.size(), [&](size_t i) {
    GradientWindow& w = g.windows[i];
    w.rect = rects[i];
    w.gx.create(w.rect.size(), CV_32F);
    w.gy.create(w.rect.size(), CV_32F);
    ForGradientBands(gray, w.rect,
                     [&](const cv::Range& rows, const cv::Mat& gx, const cv::Mat& gy) {
                       gx.copyTo(w.gx.rowRange(rows));
                       gy.copyTo(w.gy.rowRange(rows));
                     });
  });
  g.mean = MeanEdgeMagnitude(gray, inside);
  return g;
}

EdgeRegistration RegisterSamples(const std::vector<Sample>& samples, int edges,
                                 const Eigen::Vector2d& c, const SampledGradient& g,
                                 const EdgeRegistrationOptions& o) {
  const double s0 = g.mean;
  const EdgeMeans means(g, samples, edges, c);
  const CoarseTable table = BuildCoarseTable(g, samples, edges, c, o);
  std::vector<bool> active(edges, true);
  Motion first;
  EdgeRegistration out = Search(samples, active, means, table, s0, o, c, &first);
  if (!out.determined) return out;
  // Edges without contrast where they were placed (a wall meeting a wall of the same colour)
  // cannot fix the motion across them: search again without them (fewer degrees of freedom).
  std::vector<double> contrast = means(first);
  bool weak = false;
  for (int e = 0; e < edges; ++e) {
    contrast[e] /= s0;
    if (means.counts()[e] && contrast[e] < o.min_contrast) active[e] = false, weak = true;
  }
  if (weak) {
    Motion second;
    out = Search(samples, active, means, table, s0, o, c, &second);
    out.weak_edges_dropped = true;
  }
  out.contrast = contrast;  // where the first search placed the edges
  int strong = 0;
  for (int e = 0; e < edges; ++e) strong += means.counts()[e] && contrast[e] >= o.min_contrast;
  if (out.determined && strong <= 1 && out.transform.t.norm() > o.single_edge_max_shift) {
    out.held = out.transform;
    out.transform = Rigid2();
    out.single_edge_held = true;
  }
  return out;
}

}  // namespace

EdgeRegistration RegisterToBoundaryEdges(const cv::Mat& gray, const cv::Mat& inside,
                                         const cv::Mat& visible,
                                         const std::vector<BoundaryEdge>& boundary,
                                         const EdgeRegistrationOptions& o) {
  std::vector<Sample> samples = BoundarySamples(inside, visible, boundary, o);
  EdgeRegistration out;
  out.samples = samples.size();
  if (samples.size() < static_cast<size_t>(o.min_samples)) return out;
  const Eigen::Vector2d c = Centroid(samples);
  const SampledGradient g = GradientAroundSamples(gray, inside, c, o, &samples);
  return RegisterSamples(samples, static_cast<int>(boundary.size()), c, g, o);
}

EdgeRegistration RegisterToBoundaryEdges(const EdgeGradient& gradient, const cv::Mat& inside,
                                         const cv::Mat& visible,
                                         const std::vector<BoundaryEdge>& boundary,
                                         const EdgeRegistrationOptions& o) {
  const std::vector<Sample> samples = BoundarySamples(inside, visible, boundary, o);
  EdgeRegistration out;
  out.samples = samples.size();
  if (samples.size() < static_cast<size_t>(o.min_samples)) return out;
  const SampledGradient g{
      gradient.gx.size(),
      {{cv::Rect(0, 0, gradient.gx.cols, gradient.gx.rows), gradient.gx, gradient.gy}},
      gradient.mean};
  return RegisterSamples(samples, static_cast<int>(boundary.size()), Centroid(samples), g, o);
}

}  // namespace twintex
