#include "twintex/stitch/seams.h"

#include <maxflow/graph.h>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "twintex/core/local_distance.h"
#include "twintex/optimize/illumination.h"

namespace twintex {

namespace {
double ColourDistance(const cv::Vec3b& a, const cv::Vec3b& b) {
  return std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]);
}
const int kDx[4] = {1, -1, 0, 0}, kDy[4] = {0, 0, 1, -1};
}  // namespace

cv::Mat GraphCutSeam(const cv::Mat& composite, const cv::Mat& composite_mask, const cv::Mat& image,
                     const cv::Mat& mask, int band, double* cut_cost) {
  const cv::Mat new_only = mask & ~composite_mask, overlap = mask & composite_mask;
  cv::Mat take = new_only.clone();
  if (cut_cost) *cut_cost = 0;
  if (cv::countNonZero(overlap) == 0 || cv::countNonZero(new_only) == 0 || band <= 0) return take;
  const cv::Mat free_px = overlap & WithinDistance(new_only == 0, band, Outside::kNothing);
  const int rows = mask.rows, cols = mask.cols;
  cv::Mat node(rows, cols, CV_32S, cv::Scalar(-1));
  int count = 0;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (free_px.at<uchar>(r, c)) node.at<int>(r, c) = count++;
  if (count == 0) return take;
  using Graph = maxflow::Graph<double, double, double>;
  Graph g(count, 2 * count);
  g.add_node(count);
  const double kEps = 1.0;  // a cut always costs something: shorter seams are preferred
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const int p = node.at<int>(r, c);
      if (p < 0) continue;
      const double dp = ColourDistance(composite.at<cv::Vec3b>(r, c), image.at<cv::Vec3b>(r, c));
      for (int k = 0; k < 4; ++k) {
        const int rr = r + kDy[k], cc = c + kDx[k];
        if (rr < 0 || cc < 0 || rr >= rows || cc >= cols) continue;
        const int q = node.at<int>(rr, cc);
        if (q >= 0) {
          if (k % 2 == 0) {  // each pair once
            const double dq =
                ColourDistance(composite.at<cv::Vec3b>(rr, cc), image.at<cv::Vec3b>(rr, cc));
            g.add_edge(p, q, dp + dq + kEps, dp + dq + kEps);
          }
        } else if (new_only.at<uchar>(rr, cc)) {
          g.add_tweights(p, 0, 2 * dp + kEps);  // p stays composite: pays the cut to the new image
        } else if (composite_mask.at<uchar>(rr, cc)) {
          // p goes to the new image: pays the cut to the composite
          g.add_tweights(p, 2 * dp + kEps, 0);
        }
      }
    }
  const double flow = g.maxflow();
  if (cut_cost) *cut_cost = flow;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const int p = node.at<int>(r, c);
      if (p >= 0 && g.what_segment(p) == Graph::SINK) take.at<uchar>(r, c) = 255;
    }
  return take;
}

namespace {
cv::Mat Compose(const std::vector<cv::Mat>& images, const cv::Mat& labels) {
  cv::Mat composite(labels.size(), CV_8UC3, cv::Scalar::all(0));
  for (int r = 0; r < labels.rows; ++r)
    for (int c = 0; c < labels.cols; ++c) {
      const int l = labels.at<int>(r, c);
      if (l >= 0) composite.at<cv::Vec3b>(r, c) = images[l].at<cv::Vec3b>(r, c);
    }
  return composite;
}

// The values of `step(r, c, rr, cc, l, m)` over the pairs of right/down neighbours (r, c),
// (rr, cc) with different labels l, m (both images).
template <typename Step>
std::vector<double> ValuesOverSeams(const cv::Mat& labels, Step step) {
  std::vector<double> values;
  for (int r = 0; r < labels.rows; ++r)
    for (int c = 0; c < labels.cols; ++c) {
      const int l = labels.at<int>(r, c);
      if (l < 0) continue;
      for (int k : {0, 2}) {
        const int rr = r + kDy[k], cc = c + kDx[k];
        if (rr >= labels.rows || cc >= labels.cols) continue;
        const int m = labels.at<int>(rr, cc);
        if (m < 0 || m == l) continue;
        if (const auto v = step(r, c, rr, cc, l, m)) values.push_back(*v);
      }
    }
  return values;
}

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double CompositeSeamStep(const cv::Mat& img, const cv::Mat& labels) {
  return Mean(ValuesOverSeams(labels, [&](int r, int c, int rr, int cc, int, int) {
    return std::optional<double>(
        ColourDistance(img.at<cv::Vec3b>(r, c), img.at<cv::Vec3b>(rr, cc)) / 3);
  }));
}
}  // namespace

double SeamStep(const std::vector<cv::Mat>& images, const cv::Mat& labels) {
  return CompositeSeamStep(Compose(images, labels), labels);
}

SeamBrightness SeamBrightnessStep(const std::vector<cv::Mat>& images,
                                  const std::vector<cv::Mat>& masks, const cv::Mat& labels,
                                  double sigma) {
  // Both photos' V blurred over their common texels (normalised by the blurred overlap), so that
  // they are compared on the same part of the facade even where the seam runs along the edge
  // of the overlap; smooth, so computed at 1/f of the resolution (f x f block means, nearest
  // coarse pixel), from block sums taken in one pass: a pair holds coarse buffers only (on
  // herz-jesu-P8's front, full-resolution V and overlap buffers were 160 MB of the peak).
  const int f = std::max(1, static_cast<int>(sigma / 2));
  const cv::Size small((labels.cols + f - 1) / f, (labels.rows + f - 1) / f);
  // Per pair of images met at a seam: each one's blurred V over their overlap.
  std::map<std::pair<int, int>, std::array<cv::Mat, 2>> blurred;
  auto pair_values = [&](int l, int m) -> const std::array<cv::Mat, 2>& {
    auto [it, added] = blurred.try_emplace({l, m});
    if (added) {
      cv::Mat count(small, CV_32F, cv::Scalar(0));
      std::array<cv::Mat, 2> sum = {cv::Mat(small, CV_32F, cv::Scalar(0)),
                                    cv::Mat(small, CV_32F, cv::Scalar(0))};
      for (int r = 0; r < labels.rows; ++r) {
        const uchar *ml = masks[l].ptr<uchar>(r), *mm = masks[m].ptr<uchar>(r);
        const cv::Vec3b *il = images[l].ptr<cv::Vec3b>(r), *im = images[m].ptr<cv::Vec3b>(r);
        float* n = count.ptr<float>(r / f);
        float *sl = sum[0].ptr<float>(r / f), *sm = sum[1].ptr<float>(r / f);
        for (int c = 0; c < labels.cols; ++c) {
          if (!ml[c] || !mm[c]) continue;
          n[c / f] += 1;
          sl[c / f] += HsvValue(il[c]);
          sm[c / f] += HsvValue(im[c]);
        }
      }
      cv::GaussianBlur(count, count, cv::Size(0, 0), sigma / f);
      count = cv::max(count, 1e-3 * f * f);
      for (int k = 0; k < 2; ++k) {
        cv::GaussianBlur(sum[k], sum[k], cv::Size(0, 0), sigma / f);
        it->second[k] = sum[k] / count;
      }
    }
    return it->second;
  };
  const std::vector<double> steps =
      ValuesOverSeams(labels, [&](int r, int c, int, int, int l, int m) -> std::optional<double> {
        if (!masks[m].at<uchar>(r, c)) return std::nullopt;
        const auto& v = pair_values(l, m);
        return std::abs(v[0].at<float>(r / f, c / f) - v[1].at<float>(r / f, c / f));
      });
  return {Mean(steps), Median(steps)};
}

cv::Mat PoissonBlendSeams(const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& masks,
                          const cv::Mat& labels, int strip, BlendReport* report) {
  const int rows = labels.rows, cols = labels.cols;
  const cv::Mat composite = Compose(images, labels);
  auto seam_step = [&](const cv::Mat& img) { return CompositeSeamStep(img, labels); };
  BlendReport local;
  BlendReport& rep = report ? *report : local;
  rep = {};
  rep.seam_step_before = seam_step(composite);
  // Seam pixels, then the strip around them.
  cv::Mat seam(rows, cols, CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const int l = labels.at<int>(r, c);
      if (l < 0) continue;
      for (int k = 0; k < 4; ++k) {
        const int rr = r + kDy[k], cc = c + kDx[k];
        if (rr < 0 || cc < 0 || rr >= rows || cc >= cols) continue;
        const int m = labels.at<int>(rr, cc);
        if (m >= 0 && m != l) seam.at<uchar>(r, c) = 255;
      }
    }
  if (cv::countNonZero(seam) == 0 || strip <= 0) {
    rep.seam_step_after = rep.seam_step_before;
    return composite;
  }
  const cv::Mat in_strip = WithinDistance(seam == 0, strip, Outside::kNothing);
  cv::Mat index(rows, cols, CV_32S, cv::Scalar(-1));
  int n = 0;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (labels.at<int>(r, c) >= 0 && in_strip.at<uchar>(r, c)) index.at<int>(r, c) = n++;
  rep.unknowns = n;
  // Guidance difference f_p - f_q along (p, q).
  auto value = [&](int img, int r, int c, int ch) {
    return double(images[img].at<cv::Vec3b>(r, c)[ch]);
  };
  auto defined = [&](int img, int r, int c) { return masks[img].at<uchar>(r, c) != 0; };
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3);
  const double kScreen = 1e-3;  // ties each unknown weakly to the composite (a unique solution)
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const int p = index.at<int>(r, c);
      if (p < 0) continue;
      const int lp = labels.at<int>(r, c);
      double diag = kScreen;
      for (int ch = 0; ch < 3; ++ch) rhs(p, ch) += kScreen * composite.at<cv::Vec3b>(r, c)[ch];
      for (int k = 0; k < 4; ++k) {
        const int rr = r + kDy[k], cc = c + kDx[k];
        if (rr < 0 || cc < 0 || rr >= rows || cc >= cols) continue;
        const int lq = labels.at<int>(rr, cc);
        if (lq < 0) continue;  // Neumann at the texture's border
        diag += 1;
        for (int ch = 0; ch < 3; ++ch) {
          double g = 0;
          if (lp == lq) {
            g = value(lp, r, c, ch) - value(lp, rr, cc, ch);
          } else {
            int used = 0;
            for (int img : {lp, lq})
              if (defined(img, r, c) && defined(img, rr, cc))
                g += value(img, r, c, ch) - value(img, rr, cc, ch), ++used;
            g = used ? g / used : 0;
          }
          rhs(p, ch) += g;
        }
        const int q = index.at<int>(rr, cc);
        if (q >= 0)
          triplets.emplace_back(p, q, -1.0);
        else
          for (int ch = 0; ch < 3; ++ch)
            rhs(p, ch) += composite.at<cv::Vec3b>(rr, cc)[ch];  // Dirichlet
      }
      triplets.emplace_back(p, p, diag);
    }
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
  cg.setTolerance(1e-6);
  cg.setMaxIterations(2000);
  cg.compute(A);
  Eigen::MatrixXd x0(n, 3);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (const int p = index.at<int>(r, c); p >= 0)
        for (int ch = 0; ch < 3; ++ch) x0(p, ch) = composite.at<cv::Vec3b>(r, c)[ch];
  Eigen::MatrixXd x(n, 3);
  for (int ch = 0; ch < 3; ++ch) {
    x.col(ch) = cg.solveWithGuess(rhs.col(ch), x0.col(ch));
    rep.iterations = std::max(rep.iterations, static_cast<int>(cg.iterations()));
  }
  cv::Mat out = composite.clone();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (const int p = index.at<int>(r, c); p >= 0)
        for (int ch = 0; ch < 3; ++ch)
          out.at<cv::Vec3b>(r, c)[ch] =
              cv::saturate_cast<uchar>(std::isfinite(x(p, ch)) ? x(p, ch) : x0(p, ch));
  rep.seam_step_after = seam_step(out);
  return out;
}

}  // namespace twintex
