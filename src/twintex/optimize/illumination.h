// Illumination adjustment of the images stitched on one plane (paper §5.3). Beyond the paper,
// first a gain and bias per image on V (HSV value), solved jointly over every overlap of the
// plane with the first image fixed, so that a chain of three or more photos does not drift; then
// the paper's histogram specification of V: each image (in stitching order) is mapped so that its
// V histogram in the overlap with the images before it matches theirs, and the mapping is applied
// to the whole image, its non-overlap region included. Last (ours), a smooth local ratio field
// per image for what varies across the plane (view-dependent shading, vignetting).
#pragma once

#include <algorithm>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace twintex {

// HSV's V of an 8-bit BGR pixel: its largest channel (as cv::cvtColor computes it).
inline uchar HsvValue(const cv::Vec3b& bgr) { return std::max({bgr[0], bgr[1], bgr[2]}); }

// The V channel (HSV) of an 8-bit BGR image, CV_8UC1: the brightness §5.3 adjusts.
cv::Mat ValueChannel(const cv::Mat& bgr);

struct IlluminationOptions {
  bool enabled = true;    // illumination.enabled
  bool gain_bias = true;  // illumination.gain_bias: the joint per-image gain/bias (ours)
  bool histogram = true;  // illumination.histogram: §5.3's histogram specification
  // illumination.local (ours): a smooth per-image ratio field matching the images before it in
  // their overlap (Gaussian, local_sigma px), fading to 1 away from it: the view-dependent
  // brightness that one curve per image cannot take out.
  bool local = true;
  double local_sigma = 6;
  int min_overlap = 400;  // px: smaller overlaps are not used
  int samples_per_pair = 20000;
  double regularisation = 1e-5;  // pull of gain to 1 and bias to 0, per sample
  std::string Check() const;
};

struct IlluminationReport {
  std::vector<double> gain, bias;  // per image, on V in [0, 1]
  std::vector<bool> histogram;     // per image: histogram specification applied
  std::vector<bool> local;         // per image: local ratio field applied
  int pairs = 0;                   // overlapping pairs used
};

// `images` (CV_8UC3, in stitching order, the first is the reference) adjusted in place;
// `masks` (CV_8UC1) where each is defined.
void AdjustIllumination(std::vector<cv::Mat>* images, const std::vector<cv::Mat>& masks,
                        const IlluminationOptions& options, IlluminationReport* report = nullptr);

}  // namespace twintex
