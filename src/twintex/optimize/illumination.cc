#include "twintex/optimize/illumination.h"

#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace twintex {

std::string IlluminationOptions::Check() const {
  if (min_overlap < 1 || samples_per_pair < 10)
    return "illumination: min_overlap >= 1, samples_per_pair >= 10";
  if (!(regularisation >= 0)) return "illumination.regularisation must be >= 0";
  if (!(local_sigma > 0)) return "illumination.local_sigma must be positive";
  return {};
}

cv::Mat ValueChannel(const cv::Mat& bgr) {
  // Without converting H and S.
  CV_Assert(bgr.type() == CV_8UC3);
  cv::Mat v(bgr.size(), CV_8UC1);
  tbb::parallel_for(0, bgr.rows, [&](int y) {
    const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
    uchar* out = v.ptr<uchar>(y);
    for (int x = 0; x < bgr.cols; ++x) out[x] = HsvValue(in[x]);
  });
  return v;
}

namespace {

// V of the images before the current one in stitching order: each texel from the first that
// covers it.
class EarlierValues {
 public:
  EarlierValues(const cv::Mat& first, const cv::Mat& mask)
      : v_(first.size(), CV_8UC1, cv::Scalar(0)), mask_(mask.clone()) {
    ValueChannel(first).copyTo(v_, mask);
  }
  const cv::Mat& v() const { return v_; }  // CV_8UC1
  const cv::Mat& mask() const { return mask_; }
  // After image k is adjusted: it covers what the earlier ones did not.
  void Add(const cv::Mat& image, const cv::Mat& mask) {
    ValueChannel(image).copyTo(v_, mask & ~mask_);
    mask_ |= mask;
  }

 private:
  cv::Mat v_, mask_;
};

// `image` with its V channel (HSV) replaced by `value` (CV_8UC1) into `out`, where `mask` is
// set (everywhere if it is empty); `out` may be `image`. In bands of rows (the conversions are
// per texel): buffers of a band, not of the plane.
void WithValue(const cv::Mat& image, const cv::Mat& value, const cv::Mat& mask, cv::Mat* out) {
  constexpr int kBand = 64;
  tbb::parallel_for(0, (image.rows + kBand - 1) / kBand, [&](int band) {
    const cv::Range rows(band * kBand, std::min(image.rows, (band + 1) * kBand));
    cv::Mat hsv, ch[3], converted;
    cv::cvtColor(image.rowRange(rows), hsv, cv::COLOR_BGR2HSV);
    cv::split(hsv, ch);
    ch[2] = value.rowRange(rows);
    cv::merge(ch, 3, hsv);
    cv::cvtColor(hsv, converted, cv::COLOR_HSV2BGR);
    cv::Mat target = out->rowRange(rows);
    if (mask.empty())
      converted.copyTo(target);
    else
      converted.copyTo(target, mask.rowRange(rows));
  });
}

struct PairSamples {
  int i, j;
  std::vector<std::pair<float, float>> v;  // (V_i, V_j) in [0, 1]
};

}  // namespace

void AdjustIllumination(std::vector<cv::Mat>* images_io, const std::vector<cv::Mat>& masks,
                        const IlluminationOptions& o, IlluminationReport* report) {
  std::vector<cv::Mat>& images = *images_io;
  const int n = static_cast<int>(images.size());
  IlluminationReport rep;
  rep.gain.assign(n, 1.0), rep.bias.assign(n, 0.0), rep.histogram.assign(n, false),
      rep.local.assign(n, false);
  if (n < 2 || !o.enabled) {
    if (report) *report = rep;
    return;
  }
  if (o.gain_bias) {
    // Samples of every overlapping pair on a regular grid.
    std::vector<cv::Mat> values(n);
    for (int i = 0; i < n; ++i) values[i] = ValueChannel(images[i]);
    std::vector<PairSamples> pairs;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        const cv::Mat both = masks[i] & masks[j];
        const int count = cv::countNonZero(both);
        if (count < o.min_overlap) continue;
        const int stride =
            std::max(1, static_cast<int>(std::sqrt(double(count) / o.samples_per_pair)));
        PairSamples ps{i, j, {}};
        for (int y = 0; y < both.rows; y += stride)
          for (int x = 0; x < both.cols; x += stride)
            if (both.at<uchar>(y, x))
              ps.v.push_back(
                  {values[i].at<uchar>(y, x) / 255.f, values[j].at<uchar>(y, x) / 255.f});
        pairs.push_back(std::move(ps));
      }
    rep.pairs = static_cast<int>(pairs.size());
    // Unknowns (a_k, b_k) for k >= 1; image 0 keeps a = 1, b = 0. Residual of a sample:
    // (a_i V_i + b_i) - (a_j V_j + b_j); Huber weights by IRLS.
    const int m = 2 * (n - 1);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(m);
    for (int k = 0; k < n - 1; ++k) x(2 * k) = 1;
    auto ab = [&](int img) {
      return img == 0 ? Eigen::Vector2d(1, 0)
                      : Eigen::Vector2d(x(2 * (img - 1)), x(2 * (img - 1) + 1));
    };
    size_t total = 0;
    for (const auto& p : pairs) total += p.v.size();
    const double delta = 0.05;
    for (int it = 0; it < 4 && total > 0; ++it) {
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, m);
      Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m);
      const double lambda = o.regularisation * double(total) / std::max(1, n - 1);
      for (int k = 0; k < n - 1; ++k) {
        A(2 * k, 2 * k) += lambda, rhs(2 * k) += lambda;  // a -> 1
        A(2 * k + 1, 2 * k + 1) += lambda;                // b -> 0
      }
      for (const auto& p : pairs) {
        const Eigen::Vector2d ai = ab(p.i), aj = ab(p.j);
        for (const auto& [vi, vj] : p.v) {
          // Row: [V_i, 1] at i, -[V_j, 1] at j; the constant part moves to the right side.
          const double r = ai(0) * vi + ai(1) - aj(0) * vj - aj(1);
          const double w = std::abs(r) <= delta ? 1.0 : delta / std::abs(r);
          Eigen::Matrix<double, 4, 1> g;
          g << vi, 1, -vj, -1;
          int idx[4] = {p.i == 0 ? -1 : 2 * (p.i - 1), p.i == 0 ? -1 : 2 * (p.i - 1) + 1,
                        p.j == 0 ? -1 : 2 * (p.j - 1), p.j == 0 ? -1 : 2 * (p.j - 1) + 1};
          // Known part (image 0's fixed coefficients): c = g_known . x_known.
          double c = 0;
          if (p.i == 0) c += vi;  // a_0 V_i + b_0 with a_0 = 1, b_0 = 0
          if (p.j == 0) c -= vj;
          for (int a = 0; a < 4; ++a) {
            if (idx[a] < 0) continue;
            rhs(idx[a]) -= w * g(a) * c;
            for (int b = 0; b < 4; ++b)
              if (idx[b] >= 0) A(idx[a], idx[b]) += w * g(a) * g(b);
          }
        }
      }
      x = A.ldlt().solve(rhs);
    }
    for (int k = 1; k < n; ++k) {
      const Eigen::Vector2d c = ab(k);
      if (!(c(0) > 0.5 && c(0) < 2) || !std::isfinite(c(1)))
        continue;  // implausible: leave the image
      rep.gain[k] = c(0), rep.bias[k] = c(1);
      images[k].convertTo(images[k], CV_8UC3, c(0), 255 * c(1));
    }
  }
  if (o.histogram) {
    // §5.3: V histogram of each image in its overlap with the images before it, specified to
    // theirs there; the mapping applied to the whole image.
    EarlierValues before(images[0], masks[0]);
    for (int k = 1; k < n; ++k) {
      const cv::Mat overlap = masks[k] & before.mask();
      if (cv::countNonZero(overlap) >= o.min_overlap) {
        const cv::Mat v = ValueChannel(images[k]);
        double ht[256] = {0}, hr[256] = {0};
        for (int y = 0; y < overlap.rows; ++y)
          for (int x = 0; x < overlap.cols; ++x)
            if (overlap.at<uchar>(y, x)) ++ht[v.at<uchar>(y, x)], ++hr[before.v().at<uchar>(y, x)];
        for (int b = 1; b < 256; ++b) ht[b] += ht[b - 1], hr[b] += hr[b - 1];
        cv::Mat lut(1, 256, CV_8U);
        int r = 0;
        for (int b = 0; b < 256; ++b) {
          const double q = ht[b] / ht[255];
          while (r < 255 && hr[r] / hr[255] < q) ++r;
          lut.at<uchar>(b) = static_cast<uchar>(r);
        }
        cv::Mat mapped, adjusted(images[k].size(), CV_8UC3);
        cv::LUT(v, lut, mapped);
        WithValue(images[k], mapped, cv::Mat(), &adjusted);
        images[k] = adjusted;
        rep.histogram[k] = true;
      }
      before.Add(images[k], masks[k]);
    }
  }
  if (o.local) {
    // Per image in order: ratio of the earlier images' V to its own, smoothed over their
    // overlap, (G(r w) + c) / (G(w) + c): the local ratio in the overlap, 1 far from it.
    constexpr double kFade = 0.05;
    EarlierValues before(images[0], masks[0]);
    for (int k = 1; k < n; ++k) {
      const cv::Mat overlap = masks[k] & before.mask();
      if (cv::countNonZero(overlap) >= o.min_overlap) {
        const cv::Mat v = ValueChannel(images[k]);
        // The field is smooth: computed at 1/f of the resolution and interpolated back.
        const int f = std::max(1, static_cast<int>(o.local_sigma / 2));
        const cv::Size small((v.cols + f - 1) / f, (v.rows + f - 1) / f);
        const double sigma = o.local_sigma / f;
        // Each full-resolution float buffer lives only until it is reduced.
        auto reduced = [&](const cv::Mat& m, double scale) {
          cv::Mat full, out;
          m.convertTo(full, CV_32F, scale);
          cv::resize(full, out, small, 0, 0, cv::INTER_AREA);
          return out;
        };
        const cv::Mat w = reduced(overlap, 1.0 / 255), vs = reduced(v, 1),
                      bs = reduced(before.v(), 1);
        cv::Mat num, den, ww;
        cv::GaussianBlur(bs.mul(w), num, cv::Size(0, 0), sigma);
        cv::GaussianBlur(vs.mul(w), den, cv::Size(0, 0), sigma);
        cv::GaussianBlur(w, ww, cv::Size(0, 0), sigma);
        cv::Mat ratio = (num + 1.0) / (den + 1.0);
        cv::min(cv::max(ratio, 0.5), 2.0, ratio);
        cv::Mat rw, field, value;
        cv::GaussianBlur(ratio.mul(w), rw, cv::Size(0, 0), sigma);
        cv::resize((rw + kFade) / (ww + kFade), field, v.size(), 0, 0, cv::INTER_LINEAR);
        value.create(v.size(), CV_8UC1);
        tbb::parallel_for(0, v.rows, [&](int y) {
          const uchar* in = v.ptr<uchar>(y);
          const float* g = field.ptr<float>(y);
          uchar* out = value.ptr<uchar>(y);
          for (int x = 0; x < v.cols; ++x) out[x] = cv::saturate_cast<uchar>(float(in[x]) * g[x]);
        });
        WithValue(images[k], value, masks[k], &images[k]);
        rep.local[k] = true;
      }
      before.Add(images[k], masks[k]);
    }
  }
  if (report) *report = rep;
}

}  // namespace twintex
