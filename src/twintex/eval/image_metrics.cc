#include "twintex/eval/image_metrics.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace twintex {

cv::Mat Luminance(const cv::Mat& bgr) {
  cv::Mat f;
  bgr.convertTo(f, CV_32F);
  if (f.channels() == 1) return f;
  cv::Mat y;
  cv::transform(f, y, cv::Matx13f(0.114f, 0.587f, 0.299f));
  return y;
}

double Psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  if (a.size() != b.size() || a.channels() != b.channels())
    throw std::invalid_argument("Psnr: images differ in size or channels");
  cv::Mat fa, fb, diff;
  a.convertTo(fa, CV_64F);
  b.convertTo(fb, CV_64F);
  cv::absdiff(fa, fb, diff);
  diff = diff.mul(diff);
  const cv::Scalar sum = mask.empty() ? cv::sum(diff) : cv::sum(diff.setTo(0, mask == 0));
  const double count = (mask.empty() ? a.total() : cv::countNonZero(mask)) * a.channels();
  if (count == 0) return std::numeric_limits<double>::quiet_NaN();
  const double mse = (sum[0] + sum[1] + sum[2] + sum[3]) / count;
  if (mse == 0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

cv::Mat SsimMap(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size()) throw std::invalid_argument("Ssim: images differ in size");
  cv::Mat x, y;
  Luminance(a).convertTo(x, CV_64F);
  Luminance(b).convertTo(y, CV_64F);
  auto blur = [](const cv::Mat& m) {
    cv::Mat out;
    cv::GaussianBlur(m, out, cv::Size(11, 11), 1.5, 1.5, cv::BORDER_REFLECT);
    return out;
  };
  const double c1 = std::pow(0.01 * 255, 2), c2 = std::pow(0.03 * 255, 2);
  const cv::Mat mx = blur(x), my = blur(y);
  const cv::Mat sxx = blur(x.mul(x)) - mx.mul(mx);
  const cv::Mat syy = blur(y.mul(y)) - my.mul(my);
  const cv::Mat sxy = blur(x.mul(y)) - mx.mul(my);
  cv::Mat num = (2 * mx.mul(my) + c1).mul(2 * sxy + c2);
  cv::Mat den = (mx.mul(mx) + my.mul(my) + c1).mul(sxx + syy + c2);
  cv::Mat map;
  cv::divide(num, den, map);
  return map;
}

double Ssim(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  const cv::Mat map = SsimMap(a, b);
  if (mask.empty()) return cv::mean(map)[0];
  if (cv::countNonZero(mask) == 0) return std::numeric_limits<double>::quiet_NaN();
  return cv::mean(map, mask)[0];
}

}  // namespace twintex
