#include "twintex/views/view_selection.h"

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <opencv2/imgproc.hpp>

namespace twintex {

std::string SelectOptions::Check() const {
  if (lambda_gradient < 0 || lambda_consistency < 0 || lambda_persp < 0 || lambda_smooth < 0)
    return "select.lambda_* must be >= 0";
  if (!(tau >= 0 && tau < 1)) return "select.tau must be in [0, 1)";
  if (consistency_cell < 1) return "select.consistency_cell must be >= 1";
  if (!(compose_min_resolution >= 0 && compose_min_resolution <= 1))
    return "select.compose_min_resolution must be in [0, 1]";
  if (!(blend_feather >= 0 && blend_feather <= 256))
    return "select.blend_feather must be in [0, 256]";
  return {};
}

namespace {

// G: mean gradient magnitude (Sobel on luminance) over the projected region.
double MeanGradient(const ProjectedImage& p) {
  cv::Mat gray, gx, gy, mag;
  cv::cvtColor(p.image, gray, cv::COLOR_BGR2GRAY);
  gray.convertTo(gray, CV_32F);
  cv::Sobel(gray, gx, CV_32F, 1, 0, 3);
  cv::Sobel(gray, gy, CV_32F, 0, 1, 3);
  cv::magnitude(gx, gy, mag);
  cv::Mat inner;
  cv::erode(p.mask, inner, cv::Mat(), cv::Point(-1, -1), 2);  // not the mask's own edge
  if (cv::countNonZero(inner) == 0) return 0;
  return cv::mean(mag, inner)[0];
}

// C: photo-consistency against all candidates with a multivariate Gaussian (after Waechter et
// al. 2014): per cell, a robust mean and covariance of the candidates' mean colours; each
// candidate's value is the Gaussian of its colour, averaged over its cells.
std::vector<double> PhotoConsistency(const PlaneCandidates& c, int cell) {
  const size_t n = c.images.size();
  const cv::Rect inner = c.Inner();  // cells from its corner
  const int gw = (inner.width + cell - 1) / cell, gh = (inner.height + cell - 1) / cell;
  std::vector<double> sum(n, 0.0);
  std::vector<int> count(n, 0);
  for (int gy = 0; gy < gh; ++gy)
    for (int gx = 0; gx < gw; ++gx) {
      const cv::Rect rect = cv::Rect(inner.x + gx * cell, inner.y + gy * cell, cell, cell) & inner;
      std::vector<Eigen::Vector3d> colours;
      std::vector<size_t> who;
      for (size_t i = 0; i < n; ++i) {
        const ProjectedImage& p = c.images[i];
        // At least half the cell, and at least one texel (a one-texel cell at the raster's edge
        // made every candidate, seeing it or not, a black witness there).
        const cv::Rect part = rect & p.Roi();  // the candidate's mask is 0 outside Roi()
        const int needed = std::max(1, rect.area() / 2);
        if (part.area() < needed) continue;
        const cv::Mat m = p.mask(part - p.offset);
        if (cv::countNonZero(m) < needed) continue;
        const cv::Scalar mean = cv::mean(p.image(part - p.offset), m);
        colours.emplace_back(mean[0] / 255, mean[1] / 255, mean[2] / 255);
        who.push_back(i);
      }
      if (colours.size() < 2) continue;
      // Robust mean: iteratively re-weighted (Gaussian weights on the distance to the mean).
      Eigen::Vector3d mu = Eigen::Vector3d::Zero();
      for (const auto& x : colours) mu += x;
      mu /= colours.size();
      for (int it = 0; it < 5; ++it) {
        Eigen::Vector3d acc = Eigen::Vector3d::Zero();
        double w = 0;
        for (const auto& x : colours) {
          const double wi = std::exp(-(x - mu).squaredNorm() / (2 * 0.1 * 0.1));
          acc += wi * x;
          w += wi;
        }
        if (w > 1e-12) mu = acc / w;
      }
      Eigen::Matrix3d cov = Eigen::Matrix3d::Identity() * 1e-3;  // regularised
      for (const auto& x : colours) cov += (x - mu) * (x - mu).transpose() / colours.size();
      const Eigen::Matrix3d inv = cov.inverse();
      for (size_t k = 0; k < colours.size(); ++k) {
        const Eigen::Vector3d d = colours[k] - mu;
        sum[who[k]] += std::exp(-0.5 * d.dot(inv * d));
        ++count[who[k]];
      }
    }
  std::vector<double> out(n, 1.0);  // seen alone: no evidence against it
  for (size_t i = 0; i < n; ++i)
    if (count[i]) out[i] = sum[i] / count[i];
  return out;
}

// D_c: mean normalised colour difference on the overlap with the selected views' composite.
// Row loops, no masks or differences of the candidate's size: on a large wall those were most
// of view selection's memory, at the plane's peak (every candidate held).
double ColourDifference(const ProjectedImage& p, const cv::Mat& composite,
                        const cv::Mat& composite_mask) {
  const cv::Rect roi = p.Roi();
  int64_t overlap = 0, sum[3] = {0, 0, 0};
  for (int y = 0; y < roi.height; ++y) {
    const uchar* m = p.mask.ptr<uchar>(y);
    const uchar* cm = composite_mask.ptr<uchar>(y + roi.y) + roi.x;
    const cv::Vec3b* a = p.image.ptr<cv::Vec3b>(y);
    const cv::Vec3b* b = composite.ptr<cv::Vec3b>(y + roi.y) + roi.x;
    for (int x = 0; x < roi.width; ++x) {
      if (!m[x] || !cm[x]) continue;
      ++overlap;
      for (int k = 0; k < 3; ++k) sum[k] += std::abs(int(a[x][k]) - int(b[x][k]));
    }
  }
  if (overlap == 0) return -1;                 // no overlap
  const double scale = 1.0 / double(overlap);  // as cv::mean: the sums times 1 / count
  return (double(sum[0]) * scale + double(sum[1]) * scale + double(sum[2]) * scale) / (3 * 255.0);
}

// Texels of `mask` (a candidate's, over `roi` of the raster) that `observed` (the raster's) has
// not: counted in place, without the masks of the candidate's size.
int CountUnobserved(const cv::Mat& mask, const cv::Rect& roi, const cv::Mat& observed) {
  int n = 0;
  for (int y = 0; y < roi.height; ++y) {
    const uchar* m = mask.ptr<uchar>(y);
    const uchar* o = observed.ptr<uchar>(y + roi.y) + roi.x;
    for (int x = 0; x < roi.width; ++x) n += m[x] && !o[x];
  }
  return n;
}

}  // namespace

Selection SelectViews(const PlaneCandidates& c, const SelectOptions& o) {
  Selection s;
  const size_t n = c.images.size();
  const double region = std::max(1, cv::countNonZero(c.region));
  cv::Mat any(c.region.size(), CV_8UC1, cv::Scalar(0));
  for (const auto& p : c.images) any(p.Roi()) |= p.mask;
  s.coverage_candidates = cv::countNonZero(any) / region;
  if (n == 0) return s;
  // G and C, normalised by their maximum over the candidates.
  std::vector<double> G(n), C = PhotoConsistency(c, o.consistency_cell);
  if (o.resolution == SelectOptions::Resolution::kGradient) {
    for (size_t i = 0; i < n; ++i) G[i] = MeanGradient(c.images[i]);
  } else {
    // The sampling density of the view on the plane (1 / GSD) in place of the mean gradient:
    // on real facades the gradient rewards what is not resolution (relief seen from the side,
    // its shadows, things in front), so the oblique photos won (docs/view_selection.md).
    for (size_t i = 0; i < n; ++i) G[i] = c.images[i].gsd > 0 ? 1 / c.images[i].gsd : 0;
  }
  const double gmax = *std::max_element(G.begin(), G.end()),
               cmax = *std::max_element(C.begin(), C.end());
  for (size_t i = 0; i < n; ++i) {
    G[i] = gmax > 0 ? G[i] / gmax : 0;
    C[i] = cmax > 0 ? C[i] / cmax : 0;
  }
  s.gradient = G;
  cv::Mat observed(c.region.size(), CV_8UC1, cv::Scalar(0));
  cv::Mat composite(c.region.size(), CV_8UC3, cv::Scalar::all(0));
  std::vector<bool> used(n, false);
  std::vector<Eigen::Vector3d> selected_dirs;
  const double seen = cv::countNonZero(any);
  const cv::Rect whole(0, 0, any.cols, any.rows);
  while (true) {
    const double unobserved = CountUnobserved(any, whole, observed);
    if (unobserved <= o.tau * seen) break;
    int best = -1;
    SelectionStep best_step;
    for (size_t i = 0; i < n; ++i) {
      if (used[i]) continue;
      const ProjectedImage& p = c.images[i];
      const double inc = CountUnobserved(p.mask, p.Roi(), observed);
      if (inc <= 0) continue;
      SelectionStep st;
      st.candidate = i;
      st.gradient = G[i];
      st.consistency = C[i];
      st.incremental = inc / unobserved;
      const double dc =
          selected_dirs.empty() ? -1 : ColourDifference(c.images[i], composite, observed);
      st.q_smooth = dc < 0 ? 1.0 : 1.0 - dc;
      st.q_photo = (o.lambda_gradient * G[i] + o.lambda_consistency * C[i]) * st.incremental +
                   o.lambda_smooth * st.q_smooth;
      // Q_persp (Eq. 4): against the inverse normal, then the selected directions.
      const Eigen::Vector3d& v = c.images[i].direction;
      double dsum = 2 / M_PI * std::acos(std::clamp(v.dot(-c.raster.normal), -1.0, 1.0));
      for (const auto& u : selected_dirs)
        dsum += 1 / M_PI * std::acos(std::clamp(v.dot(u), -1.0, 1.0));
      st.q_persp = 1 - dsum / (selected_dirs.size() + 1);
      st.q = st.q_photo + o.lambda_persp * st.q_persp;
      if (best < 0 || st.q > best_step.q) {
        best = static_cast<int>(i);
        best_step = st;
      }
    }
    if (best < 0) break;
    used[best] = true;
    const ProjectedImage& p = c.images[best];
    // The first selected stays on top.
    p.image.copyTo(composite(p.Roi()), p.mask & ~observed(p.Roi()));
    observed(p.Roi()) |= p.mask;
    selected_dirs.push_back(p.direction);
    best_step.coverage_after = cv::countNonZero(observed) / region;
    s.steps.push_back(best_step);
  }
  return s;
}

}  // namespace twintex
