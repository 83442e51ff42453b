// Image comparison metrics: PSNR and SSIM (Wang et al. 2004) over a mask.
#pragma once

#include <opencv2/core.hpp>

namespace twintex {

// Luminance Y = 0.299 R + 0.587 G + 0.114 B of a BGR image (8-bit or float), as CV_32FC1 in
// the input's value range.
cv::Mat Luminance(const cv::Mat& bgr);

// PSNR in dB over the pixels where `mask` is non-zero (all pixels if empty), peak 255, all
// channels. +inf when identical.
double Psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = cv::Mat());

// SSIM map on luminance: 11x11 Gaussian window, sigma 1.5, C1 = (0.01 * 255)^2,
// C2 = (0.03 * 255)^2, population covariances (as Wang et al.; skimage with
// gaussian_weights=True, use_sample_covariance=False, data_range=255). Borders reflect.
cv::Mat SsimMap(const cv::Mat& a, const cv::Mat& b);
// Mean SSIM over `mask` (all pixels if empty).
double Ssim(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = cv::Mat());

}  // namespace twintex
