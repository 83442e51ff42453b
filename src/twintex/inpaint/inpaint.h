// Inpainting of the texels no photo observed (paper §5.3). Backends: `structure` (ours, the
// default: structure_inpaint), `mmrp` (the paper's diffusion inpainting: mmrp), and the baselines
// `telea` (OpenCV, Telea 2004) and `shiftmap` (OpenCV xphoto, He and Sun 2012). The known region is
// always returned unchanged.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "twintex/inpaint/mmrp.h"
#include "twintex/inpaint/structure_inpaint.h"
#include "twintex/lines/line_segment.h"

namespace twintex {

enum class InpaintBackend { kStructure, kMmrp, kTelea, kShiftmap };
InpaintBackend ParseInpaintBackend(const std::string& name);  // throws std::invalid_argument
std::string ToString(InpaintBackend backend);

struct InpaintOptions {
  InpaintBackend backend = InpaintBackend::kStructure;  // inpaint.backend
  double telea_radius = 5;                              // px
  StructureInpaintOptions structure;
  MmrpOptions mmrp;
  std::string Check() const;
  // Whether the backend uses the facade's principal line directions (structure; MMNI).
  bool UsesLineDirections() const {
    return backend == InpaintBackend::kStructure || backend == InpaintBackend::kMmrp;
  }
};

// The facade's principal line directions (radians) from its lines: merged into long lines,
// clustered as LoL2 (§5.1) and weighted by length. Lines in the hole are ignored.
std::vector<double> LineDirections(const LineSet& lines, const cv::Size& size);
// The same from the image itself (ELSED on the known region).
std::vector<double> DetectLineDirections(const cv::Mat& image, const cv::Mat& known);
// Segments from a text file, one "x1 y1 x2 y2" per line (# comments); throws InputError.
LineSet ReadLineFile(const std::string& path);

struct InpaintResult {
  cv::Mat image;
  double seconds = 0;
  StructureInpaintReport structure;  // for the structure backend
  MmrpReport mmrp;                   // for the mmrp backend
};

// `image` 8-bit BGR, `known` 8-bit (non-zero: keep, and the only source). `directions`: for
// `structure` and MMNI (may be empty). `fill`: the texels to fill (default: all that are not
// known); everything else is returned unchanged.
InpaintResult Inpaint(const cv::Mat& image, const cv::Mat& known, const InpaintOptions& options,
                      const std::vector<double>& directions = {}, const cv::Mat& fill = {});

}  // namespace twintex
