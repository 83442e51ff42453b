// Label optimisation over candidate shifts (He and Sun 2012, §3.3, after Pritch et al.'s
// shift-map): every hole pixel p copies from p + s, one shift s of a small candidate set (the
// dominant offsets and their lattice), chosen to minimise the seam cost
//   E = sum over 4-neighbours p ~ q of |I(p + s_p) - I(p + s_q)|^2 + |I(q + s_p) - I(q + s_q)|^2
// with known pixels fixed at s = 0, by alpha-expansion with graph cuts (Boykov et al. 2001,
// libmaxflow). Non-submodular pair terms are truncated (Rother et al. 2005) and a move is kept
// only if the true energy goes down.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace twintex {

struct ShiftLabelReport {
  double energy_before = 0, energy_after = 0;
  int moves = 0;  // expansions accepted
};

// `image` CV_8UC3; `known` and `hole` CV_8UC1 (non-zero = yes); `offsets` CV_32SC2, the current
// shift of every hole pixel (p + offset known), updated in place; `shifts` the labels. Hole
// pixels are only moved to shifts whose source is known, and only where `movable` (CV_8UC1) is
// non-zero (default: the whole hole); the others keep their shifts and count as neighbours.
void OptimizeShiftLabels(const cv::Mat& image, const cv::Mat& known, const cv::Mat& hole,
                         const std::vector<cv::Point>& shifts, int cycles, cv::Mat* offsets,
                         ShiftLabelReport* report = nullptr, const cv::Mat& movable = {});

// The energy E above for `offsets` (for tests and reports).
double ShiftLabelEnergy(const cv::Mat& image, const cv::Mat& known, const cv::Mat& hole,
                        const cv::Mat& offsets);

}  // namespace twintex
