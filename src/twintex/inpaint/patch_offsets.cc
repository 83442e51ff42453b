#include "twintex/inpaint/patch_offsets.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

namespace twintex {
namespace {

// Sum of squared differences of the patches at a and b (top-left corners), 3 channels.
int64_t PatchSsd(const cv::Mat& img, cv::Point a, cv::Point b, int patch, int64_t bound) {
  int64_t d = 0;
  for (int y = 0; y < patch; ++y) {
    const uchar* pa = img.ptr<uchar>(a.y + y) + 3 * a.x;
    const uchar* pb = img.ptr<uchar>(b.y + y) + 3 * b.x;
    for (int x = 0; x < 3 * patch; ++x) {
      const int e = int(pa[x]) - int(pb[x]);
      d += e * e;
    }
    if (d >= bound) return d;
  }
  return d;
}

}  // namespace

std::vector<cv::Point> DominantOffsets(const cv::Mat& image, const cv::Mat& known,
                                       const PatchOffsetOptions& o) {
  const int p = o.patch;
  const int w = image.cols - p + 1, h = image.rows - p + 1;
  if (w < 4 || h < 4) return {};
  // Patches entirely known (top-left indexed).
  cv::Mat whole;
  cv::erode(known != 0, whole, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(p, p)),
            cv::Point(0, 0));
  auto valid = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < w && y < h && whole.at<uchar>(y, x);
  };
  const double min_d = o.min_offset_fraction * std::max(image.cols, image.rows);
  const double min_d2 = min_d * min_d;
  std::mt19937 rng(o.seed);
  std::uniform_int_distribution<int> ux(0, w - 1), uy(0, h - 1);
  cv::Mat nnf(h, w, CV_32SC2, cv::Scalar(0, 0));
  cv::Mat cost(h, w, CV_64F, cv::Scalar(1e300));
  auto try_offset = [&](int x, int y, cv::Point off) {
    const int tx = x + off.x, ty = y + off.y;
    if (double(off.x) * off.x + double(off.y) * off.y < min_d2 || !valid(tx, ty)) return;
    double& c = cost.at<double>(y, x);
    const int64_t d = PatchSsd(image, {x, y}, {tx, ty}, p, int64_t(std::min(c, 9e18)));
    if (d < c) c = double(d), nnf.at<cv::Vec2i>(y, x) = cv::Vec2i(off.x, off.y);
  };
  std::vector<cv::Point> sites;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (valid(x, y)) sites.emplace_back(x, y);
  if (sites.empty()) return {};
  for (const cv::Point& s : sites)
    for (int t = 0; t < 4; ++t) try_offset(s.x, s.y, cv::Point(ux(rng), uy(rng)) - s);
  const int radius = std::max(w, h);
  for (int it = 0; it < o.iterations; ++it) {
    const bool forward = it % 2 == 0;
    const int dir = forward ? -1 : 1;
    for (size_t k = 0; k < sites.size(); ++k) {
      const cv::Point s = sites[forward ? k : sites.size() - 1 - k];
      for (const cv::Point n : {cv::Point(s.x + dir, s.y), cv::Point(s.x, s.y + dir)})
        if (valid(n.x, n.y)) {
          const cv::Vec2i v = nnf.at<cv::Vec2i>(n.y, n.x);
          try_offset(s.x, s.y, {v[0], v[1]});
        }
      const cv::Vec2i cur = nnf.at<cv::Vec2i>(s.y, s.x);
      for (int r = radius; r >= 1; r /= 2) {
        std::uniform_int_distribution<int> u(-r, r);
        try_offset(s.x, s.y, {cur[0] + u(rng), cur[1] + u(rng)});
      }
    }
  }
  // Histogram of the offsets (one bin per pixel), smoothed; peaks by non-maximum suppression.
  const int hw = 2 * w + 1, hh = 2 * h + 1;
  cv::Mat hist(hh, hw, CV_32F, cv::Scalar(0));
  for (const cv::Point& s : sites) {
    if (cost.at<double>(s.y, s.x) >= 1e299) continue;
    const cv::Vec2i v = nnf.at<cv::Vec2i>(s.y, s.x);
    hist.at<float>(v[1] + h, v[0] + w) += 1;
  }
  cv::GaussianBlur(hist, hist, cv::Size(0, 0), std::sqrt(2.0));
  cv::Mat dilated;
  cv::dilate(hist, dilated, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(9, 9)));
  std::vector<std::pair<float, cv::Point>> peaks;
  for (int y = 0; y < hh; ++y)
    for (int x = 0; x < hw; ++x) {
      const float v = hist.at<float>(y, x);
      if (v > 0.5f && v >= dilated.at<float>(y, x)) peaks.push_back({v, cv::Point(x - w, y - h)});
    }
  std::sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) {
    return a.first != b.first
               ? a.first > b.first
               : (a.second.y != b.second.y ? a.second.y < b.second.y : a.second.x < b.second.x);
  });
  std::vector<cv::Point> out;
  for (const auto& pk : peaks) {
    if (out.size() >= static_cast<size_t>(o.count)) break;
    out.push_back(pk.second);
  }
  return out;
}

std::vector<double> PrincipalDirections(const std::vector<double>& angles,
                                        const std::vector<double>& weights) {
  // Weighted votes in 1-degree bins over [0, 180), smoothed circularly.
  std::vector<double> bins(180, 0.0);
  for (size_t i = 0; i < angles.size(); ++i) {
    double a = std::fmod(angles[i] * 180 / M_PI, 180.0);
    if (a < 0) a += 180;
    bins[static_cast<int>(a) % 180] += weights[i];
  }
  std::vector<double> smooth(180, 0.0);
  for (int b = 0; b < 180; ++b)
    for (int d = -2; d <= 2; ++d) smooth[b] += bins[(b + d + 180) % 180] * (3 - std::abs(d));
  const int first =
      static_cast<int>(std::max_element(smooth.begin(), smooth.end()) - smooth.begin());
  if (smooth[first] <= 0) return {};
  // The second: the strongest at least 60 degrees from the first (a facade's verticals, rather
  // than the diagonals of arches and gables), else at least 30.
  int second = -1;
  for (const int min_separation : {60, 30}) {
    for (int b = 0; b < 180; ++b) {
      const int sep = std::min(std::abs(b - first), 180 - std::abs(b - first));
      if (sep >= min_separation && smooth[b] > 0 && (second < 0 || smooth[b] > smooth[second]))
        second = b;
    }
    if (second >= 0) break;
  }
  std::vector<double> out = {(first + 0.5) * M_PI / 180};
  if (second >= 0) out.push_back((second + 0.5) * M_PI / 180);
  return out;
}

std::vector<cv::Point> LatticeOffsets(const std::vector<cv::Point>& offsets,
                                      const std::vector<double>& directions, int reach) {
  auto angle_of = [](cv::Point v) {
    double a = std::atan2(double(v.y), double(v.x));
    if (a < 0) a += M_PI;
    return a >= M_PI ? a - M_PI : a;
  };
  auto separation = [](double a, double b) {
    const double d = std::abs(a - b);
    return std::min(d, M_PI - d);
  };
  // The basis: per principal direction the strongest offset along it (offsets come strongest
  // first).
  std::vector<cv::Point> basis;
  if (directions.size() >= 2) {
    for (double d : {directions[0], directions[1]})
      for (const cv::Point& v : offsets)
        if (separation(angle_of(v), d) <= 10 * M_PI / 180) {
          basis.push_back(v);
          break;
        }
  } else if (!offsets.empty()) {
    basis.push_back(offsets[0]);
    for (const cv::Point& v : offsets)
      if (separation(angle_of(v), angle_of(offsets[0])) > 30 * M_PI / 180) {
        basis.push_back(v);
        break;
      }
  }
  std::vector<cv::Point> out = offsets;
  auto add = [&](cv::Point v) {
    if ((v.x || v.y) && std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
  };
  if (basis.size() == 1)
    for (int m = -reach; m <= reach; ++m) add(basis[0] * m);
  if (basis.size() == 2)
    for (int m = -reach; m <= reach; ++m)
      for (int n = -reach; n <= reach; ++n) add(basis[0] * m + basis[1] * n);
  return out;
}

}  // namespace twintex
