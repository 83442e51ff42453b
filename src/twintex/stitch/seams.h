// Seams and blending (paper §5.2, after Kwatra et al. 2003 and Pérez et al. 2003): graph-cut
// seams between overlapping warped images, then Poisson blending in a strip along the seams.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace twintex {

// Where a newly added image replaces the composite: its pixels the composite lacks, plus the
// part of the overlap the minimum cut (libmaxflow) gives it. The cut runs inside the overlap
// within `band` px of the new-only pixels; cost of cutting between neighbours s, t:
// |A(s) - B(s)| + |A(t) - B(t)| (A composite, B new image, colour L1). Returns CV_8UC1 255/0.
cv::Mat GraphCutSeam(const cv::Mat& composite, const cv::Mat& composite_mask, const cv::Mat& image,
                     const cv::Mat& mask, int band, double* cut_cost = nullptr);

struct BlendReport {
  size_t unknowns = 0;
  int iterations = 0;
  double seam_step_before = 0, seam_step_after = 0;  // mean |colour difference| across seams
};

// Mean |colour difference| (L1 / 3) across the seams of `labels` in the composite of `images`.
double SeamStep(const std::vector<cv::Mat>& images, const cv::Mat& labels);

// The brightness step across the seams, independent of the texture: at every pair of
// neighbours with different labels, |V_a - V_b| of the two images' V (HSV value, Gaussian
// blurred, sigma `sigma` px: brightness, not texture) over the texels both images cover, so
// that both are seen on the same part of the facade; 0 without seams. The median is robust to
// what differs in content rather than brightness (an unmodelled occluder seen in one photo).
struct SeamBrightness {
  double mean = 0, median = 0;
};
SeamBrightness SeamBrightnessStep(const std::vector<cv::Mat>& images,
                                  const std::vector<cv::Mat>& masks, const cv::Mat& labels,
                                  double sigma = 8);

// Poisson blending in a strip of `strip` px on each side of the seams of `labels` (CV_32S, index
// into `images`, -1 where no image): inside the strip the result's gradients follow the images'
// own (across a seam, the mean of both), outside it and at its border the composite is kept.
// `images` CV_8UC3, `masks` CV_8UC1 (where each image is defined). Solved per channel with
// conjugate gradient. Returns the blended CV_8UC3 composite.
cv::Mat PoissonBlendSeams(const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& masks,
                          const cv::Mat& labels, int strip, BlendReport* report = nullptr);

}  // namespace twintex
