#include "twintex/eval/inpaint_metrics.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "twintex/eval/image_metrics.h"

namespace twintex {
namespace {

void Gradients(const cv::Mat& bgr, cv::Mat* gx, cv::Mat* gy) {
  const cv::Mat y = Luminance(bgr);
  cv::Sobel(y, *gx, CV_32F, 1, 0);
  cv::Sobel(y, *gy, CV_32F, 0, 1);
}

constexpr int kCell = 16, kBins = 9;

}  // namespace

double HogStructureSimilarity(const cv::Mat& result, const cv::Mat& truth, const cv::Mat& hole,
                              double min_inside, size_t* cells) {
  cv::Mat ax, ay, bx, by;
  Gradients(result, &ax, &ay);
  Gradients(truth, &bx, &by);
  double sum = 0;
  size_t n = 0;
  for (int y0 = 0; y0 + kCell <= hole.rows; y0 += kCell)
    for (int x0 = 0; x0 + kCell <= hole.cols; x0 += kCell) {
      const cv::Rect cell(x0, y0, kCell, kCell);
      if (cv::countNonZero(hole(cell)) < min_inside * kCell * kCell) continue;
      double ha[kBins] = {0}, hb[kBins] = {0};
      for (int y = y0; y < y0 + kCell; ++y)
        for (int x = x0; x < x0 + kCell; ++x) {
          auto vote = [&](const cv::Mat& gx, const cv::Mat& gy, double* h) {
            const float u = gx.at<float>(y, x), v = gy.at<float>(y, x);
            const double m = std::hypot(u, v);
            if (m <= 0) return;
            double a = std::atan2(v, u) * 180 / M_PI;
            if (a < 0) a += 180;
            h[std::min(kBins - 1, static_cast<int>(a / (180.0 / kBins)))] += m;
          };
          vote(ax, ay, ha);
          vote(bx, by, hb);
        }
      double dot = 0, na = 0, nb = 0;
      for (int k = 0; k < kBins; ++k)
        dot += ha[k] * hb[k], na += ha[k] * ha[k], nb += hb[k] * hb[k];
      sum += (na == 0 && nb == 0) ? 1.0 : (na == 0 || nb == 0) ? 0.0 : dot / std::sqrt(na * nb);
      ++n;
    }
  if (cells) *cells = n;
  return n ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

double SharpnessRatio(const cv::Mat& result, const cv::Mat& truth, const cv::Mat& hole) {
  cv::Mat ax, ay, bx, by, ma, mb;
  Gradients(result, &ax, &ay);
  Gradients(truth, &bx, &by);
  cv::magnitude(ax, ay, ma);
  cv::magnitude(bx, by, mb);
  const double t = cv::mean(mb, hole)[0];
  return t > 0 ? cv::mean(ma, hole)[0] / t : std::numeric_limits<double>::quiet_NaN();
}

InpaintMetrics MeasureInpainting(const cv::Mat& result, const cv::Mat& truth,
                                 const cv::Mat& hole_in) {
  const cv::Mat hole = hole_in != 0;
  InpaintMetrics m;
  m.psnr = Psnr(result, truth, hole);
  m.ssim = Ssim(result, truth, hole);
  m.structure = HogStructureSimilarity(result, truth, hole, 0.75, &m.cells);
  m.sharpness = SharpnessRatio(result, truth, hole);
  return m;
}

}  // namespace twintex
