// Straightness of the long lines of a texture (issue #5: lines over 200 px straight to within
// 0.5 px RMS). A warp that bends a facade line shows here; the detector alone would not tell,
// since it returns straight segments whatever the edge does.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "twintex/core/textured_model.h"

namespace twintex {

struct LineStraightness {
  size_t lines = 0;     // long lines measured
  double rms_mean = 0;  // mean over lines of the RMS distance of their edge pixels (px)
  double rms_max = 0;
  double straight_fraction = 0;  // of lines with RMS <= 0.5 px
  // MeasureTruthLines only: the truth's single straight edges, and those the output lacks.
  size_t truth_lines = 0, missing = 0;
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

// Against ground truth (`truth` and `output` on one raster, as eval rectifies them): the long
// lines of `truth` that are single straight edges there (Canny edge pixels of one polarity along
// at least 80 % of the line, within 0.25 output px RMS of straight, and no parallel edge of that
// polarity within the search below), and for each the RMS from straight of the same edge in
// `output`: the offset (within +-3 output px of the true line) where most of its edge pixels of
// that polarity lie; then along each piece of the line (about 50 output px), those within 1.5 px
// of the offset (within 2.5 px of the line's) where most of the piece's lie. A shifted edge is
// straight; a bent or broken one (a warp's kink, a step at a seam) is not: a step of h half way
// gives an RMS of h / 4. An edge the output shows along less than half the line is counted in
// `missing`. `texels_per_px`: raster texels per output texel (the RMS and `min_length` are in
// output texels). This measure has no floor of its own: on the truth itself every line is straight.
// `straight_rms`: the RMS (output px) up to which a line counts as straight.
LineStraightness MeasureTruthLines(const cv::Mat& truth, const cv::Mat& output, const cv::Mat& mask,
                                   double texels_per_px, double min_length = 200,
                                   double straight_rms = 0.5);

// Lines counted, their RMS weighted by count, the larger maximum.
LineStraightness CombineLineStraightness(const std::vector<LineStraightness>& parts);

// Atlas by atlas, the texels the model's faces use (their UV polygons, rasterised).
std::vector<cv::Mat> AtlasUseMasks(const TexturedModel& model);

// The long lines of all of a model's atlases together (in the texels its faces use).
LineStraightness MeasureTextureLines(const TexturedModel& model, double min_length = 200);

}  // namespace twintex
