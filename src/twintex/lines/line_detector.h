// Line segment detection (paper §5.1, LoL0 input): ELSED (Suárez et al., Pattern Recognition
// 2022), written here from its paper, and OpenCV's LSD as the alternative (lines.detector).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "twintex/lines/line_segment.h"

namespace twintex {

struct ElsedOptions {
  double sigma = 1.0;           // Gaussian smoothing (5 x 5 kernel)
  int gradient_threshold = 30;  // |dx| + |dy| below this is not an edge pixel
  int anchor_threshold = 8;     // an anchor exceeds its two across-edge neighbours by this
  int scan_interval = 2;        // anchors are looked for on every n-th row and column
  double min_length = 15;       // pixels; shorter segments are dropped
  double pixel_to_line = 1.5;   // a pixel farther than this from the fitted line is an outlier
  int max_outliers = 3;         // consecutive outliers that end a segment
  int max_jump = 5;             // pixels a segment may jump over a gap in its direction
  double validation_threshold = 0.15;  // max fraction of pixels whose gradient disagrees
  std::string Check() const;
};

// ELSED: edge drawing from anchors sorted by gradient, fitting segments pixel by pixel while
// drawing (a segment ends after max_outliers consecutive outliers), jumps over small gaps along
// the segment's direction, and validation by gradient orientation. `gray` is CV_8UC1.
LineSet DetectElsed(const cv::Mat& gray, const ElsedOptions& options = {});

// OpenCV's LSD (von Gioi et al.), standard refinement.
LineSet DetectLsd(const cv::Mat& gray);

enum class LineDetector { kElsed, kLsd };
LineDetector ParseLineDetector(const std::string& name);  // "elsed" | "lsd"; throws otherwise
std::string ToString(LineDetector detector);
LineSet DetectSegments(const cv::Mat& gray, LineDetector detector, const ElsedOptions& elsed = {});

}  // namespace twintex
