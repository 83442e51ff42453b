// Structure-guided exemplar inpainting (paper §5.3, "fast structure-guided" alternative to the
// diffusion model; ours): the hole is filled by copying the known facade along its own
// repetitions. The dominant patch offsets (He and Sun 2012, patch_offsets) and their lattice
// along the LoL2 principal directions are the candidate shifts of a multi-scale PatchMatch
// (Barnes et al. 2009) on the offset field, with a coherence term so that whole windows are
// copied; the hole is split along the second principal direction (as the paper's MMNI splits its
// masks) and the parts filled one after another, each seeing its predecessors' fill. At the
// coarsest level the labelling of the hole's interior over the candidate shifts is then
// optimised globally by graph cuts (He and Sun's step); the finer levels refine it by
// PatchMatch, with the lattice shifts re-fitted at each level.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "twintex/inpaint/patch_offsets.h"

namespace twintex {

struct StructureInpaintOptions {
  int patch = 9;                // px, odd
  int coarse_size = 256;        // longer side of the coarsest level
  int coarse_iterations = 5;    // PatchMatch sweeps at the coarsest level (label_cycles = 0 only)
  int fine_iterations = 2;      // at each finer level
  int lattice_reach = 3;        // lattice shifts m a + n b with |m|, |n| <= this
  double coarse_search = 0.25;  // random-search radius at the coarsest level, x its longer side
  double coherence = 1000;      // cost per 4-neighbour copying with another offset (SSD units)
  bool split = true;            // MMNI-style split along the second principal direction
  int label_cycles = 2;         // alpha-expansion cycles over the candidate shifts at the coarsest
                                // level (He and Sun's label optimisation, shift_labels); 0 = off
  PatchOffsetOptions offsets;
  unsigned seed = 1;
};

struct StructureInpaintReport {
  size_t hole_pixels = 0;
  int levels = 0;
  std::vector<cv::Point> offsets;  // candidate shifts at full resolution (dominant + lattice)
  int parts = 0;                   // of the split
  double label_energy_before = 0, label_energy_after = 0;  // seam energy of the coarsest level
};

// `mask` (CV_8UC1) as 0 / 255: `mask` itself where it is already (no copy: on a large plane
// each copy of its masks is a byte a texel), else mask != 0.
cv::Mat BinaryMask(const cv::Mat& mask);
// What to fill: `fill` non-zero (empty: everything) and `known` (0 / 255) zero; `fill` itself
// where it already is that.
cv::Mat HoleMask(const cv::Mat& known, const cv::Mat& fill);

// `image` 8-bit BGR; `known` non-zero where kept (the only copy sources). `directions`:
// principal line directions (radians, PrincipalDirections), may be empty. `fill`: the texels to
// fill (default: all that are not known); others are left as they are. Returns the image with
// the hole filled.
cv::Mat InpaintStructure(const cv::Mat& image, const cv::Mat& known,
                         const std::vector<double>& directions,
                         const StructureInpaintOptions& options,
                         StructureInpaintReport* report = nullptr, const cv::Mat& fill = {});

}  // namespace twintex
