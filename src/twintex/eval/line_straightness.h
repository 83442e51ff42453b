// Straightness of the long lines of a texture (issue #5: lines over 200 px straight to within
// 0.5 px RMS). A warp that bends a facade line shows here; the detector alone would not tell,
// since it returns straight segments whatever the edge does.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "twintex/core/textured_model.h"

namespace twintex {

struct LineStraightness {
  size_t lines = 0;        // long lines measured
  double rms_mean = 0;     // mean over lines of the RMS distance of their edge pixels (px)
  double rms_max = 0;
  double straight_fraction = 0;  // of lines with RMS <= 0.5 px
};

// Lines: ELSED segments merged loosely (|cos| >= 0.99, ends within 4 px of the line, gaps up to
// 20 px) into lines of at least `min_length` px. Per line, the Canny edge pixels within 2.5 px
// of it whose gradient is within 20 degrees of its normal and of the majority polarity (so the
// other side of a thin bar does not count), a total least-squares line through them, and the
// RMS of their distances to it (sub-pixel: each edge pixel is moved along the gradient to the
// parabola peak of the gradient magnitude). NaN figures when no line is long enough.
// `mask` (optional, non-zero = texture in use): lines and edge pixels elsewhere, such as an atlas
// chart's border against the unused background, are left out.
LineStraightness MeasureLineStraightness(const cv::Mat& image, const cv::Mat& mask = {},
                                         double min_length = 200);

// Atlas by atlas, the texels the model's faces use (their UV polygons, rasterised).
std::vector<cv::Mat> AtlasUseMasks(const TexturedModel& model);

// The long lines of all of a model's atlases together (in the texels its faces use).
LineStraightness MeasureTextureLines(const TexturedModel& model, double min_length = 200);

}  // namespace twintex
