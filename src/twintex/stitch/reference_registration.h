// Registration of a photo to the photos already stitched on a plane whose poses were refined
// (stitch/pose_refinement; ours, not in the paper): the shift, within +-radius px, that best
// correlates its gradient magnitude with theirs where both see the plane (normalised
// cross-correlation, sub-pixel by parabolas). Their poses are known to a fraction of a pixel;
// B_i alone is often ambiguous for a photo whose own pose could not be refined (few edges, or
// close to the building).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace twintex {

struct ReferenceRegistration {
  bool determined = false;
  Eigen::Vector2d shift = Eigen::Vector2d::Zero();  // projection -> B_i's frame
  double score = 0;                                 // correlation at the best shift
  int overlap = 0;                                  // texels compared
};

// `gray`, `mask`: the projection (8-bit) and where it sees the plane; `reference`,
// `reference_mask`: the refined photos' grey, stitched, and where they cover. Not determined when
// the overlap is under 2500 texels, the best correlation under 0.5 or on the search's edge.
ReferenceRegistration RegisterToReference(const cv::Mat& gray, const cv::Mat& mask,
                                          const cv::Mat& reference, const cv::Mat& reference_mask,
                                          int radius);

}  // namespace twintex
