// Dominant patch offsets of a facade (after He and Sun 2012, "Statistics of patch offsets for
// image completion"): for patches of the known region, the offset to their most similar patch
// farther than a minimum distance, found by PatchMatch (Barnes et al. 2009); the peaks of the
// offsets' histogram are the facade's repetitions (window spacing, floor height).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace twintex {

struct PatchOffsetOptions {
  int patch = 7;                          // px, odd
  int count = 24;                         // peaks kept
  double min_offset_fraction = 1.0 / 15;  // of the longer side: shorter offsets are not repetitions
  int iterations = 4;                     // PatchMatch sweeps
  unsigned seed = 1;
};

// Offsets (dx, dy) in pixels of `image`, strongest first. `known`: non-zero where the image may
// be used. Returns fewer than `count` when the histogram has fewer peaks.
std::vector<cv::Point> DominantOffsets(const cv::Mat& image, const cv::Mat& known,
                                       const PatchOffsetOptions& options);

// The principal directions of a facade's structural lines (LoL2 clusters' angles weighted by
// their members): the first, and the strongest one at least 60 degrees from it (else 30). Radians
// in [0, π); an empty result when there are no lines.
std::vector<double> PrincipalDirections(const std::vector<double>& angles,
                                        const std::vector<double>& weights);

// Lattice shifts: integer combinations m a + n b (|m|, |n| <= `reach`, not both 0) of the
// strongest offsets along the two principal directions (within 10 degrees), appended to
// `offsets` without duplicates. Without directions, the two strongest non-parallel offsets.
std::vector<cv::Point> LatticeOffsets(const std::vector<cv::Point>& offsets,
                                      const std::vector<double>& directions, int reach = 3);

}  // namespace twintex
