// Inpainting figures inside the hole (issue #6). PSNR and SSIM alone reward blur, so also: a
// structure score (oriented-gradient histograms, result against truth) and a sharpness ratio.
#pragma once

#include <opencv2/core.hpp>

namespace twintex {

struct InpaintMetrics {
  double psnr = 0;       // dB, inside the hole, all channels
  double ssim = 0;       // luminance, Gaussian window sigma 1.5, mean inside the hole
  double structure = 0;  // mean cosine similarity of 9-bin HOG over 16x16 cells >= 75 % in the hole
  size_t cells = 0;      // cells counted in `structure`
  double sharpness =
      0;  // mean gradient magnitude of the result over that of the truth, in the hole
};

// Unsigned orientation (0-180°) histograms of 9 bins, Sobel, magnitude-weighted, of the 16x16
// cells lying at least `min_inside` in `hole`; per cell the cosine similarity of result and
// truth (1 where both are flat, 0 where only one is). NaN without such cells.
double HogStructureSimilarity(const cv::Mat& result, const cv::Mat& truth, const cv::Mat& hole,
                              double min_inside = 0.75, size_t* cells = nullptr);

// Mean Sobel gradient magnitude (luminance) of `result` in `hole` over that of `truth`.
double SharpnessRatio(const cv::Mat& result, const cv::Mat& truth, const cv::Mat& hole);

// All of the above; `hole` non-zero where the image was filled.
InpaintMetrics MeasureInpainting(const cv::Mat& result, const cv::Mat& truth, const cv::Mat& hole);

}  // namespace twintex
