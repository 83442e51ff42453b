// Rigid registration of a projected photo to the proxy boundary B_i by its image edges. Not in
// the paper, which registers LoL0 end points by ICP (stitch/icp): on facades the windows' lines
// run parallel to B_i a few pixels away and pull ICP off. Here the rigid motion is searched
// exhaustively (rotation steps x every integer shift, then sub-pixel refinement) for the largest
// image gradient across B_i along its whole length, so that a continuous boundary edge wins over
// interrupted window edges.
#pragma once

#include <cmath>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "twintex/lines/levels_of_lines.h"
#include "twintex/stitch/icp.h"

namespace twintex {

struct EdgeRegistrationOptions {
  double max_shift = 30;        // registration.max_shift (px): the search radius
  double max_rotation_deg = 1;  // registration.max_rotation_deg
  double rotation_step_deg = 0.25;
  // registration.shift_prior: the score loses shift_prior x (|shift| / max_shift)^2, so that of
  // two near-equal maxima (a facade's repeated horizontal lines) the smaller motion wins.
  double shift_prior = 3;
  double sample_step = 1.5;  // px between samples along B_i
  int min_samples = 40;      // per direction; fewer: that direction is not determined
  // registration.min_contrast: an edge whose mean gradient across it, where the search put it,
  // is below this x the photo's mean gradient does not take part (a second search without it).
  double min_contrast = 1.5;
  // registration.single_edge_max_shift (px): when one boundary edge alone fixes the motion (the
  // others unseen or without contrast), a shift beyond this is not taken: a facade's bands run
  // parallel to its edges, and one edge cannot tell them from itself (synthetic building, true
  // poses: such shifts made it worse in 7 of 10 cases over three seeds). Identity then.
  // StitchPlane applies it to the first image of a plane only.
  double single_edge_max_shift = 3;
  std::string Check() const;
};

struct EdgeRegistration {
  Rigid2 transform;         // projection -> B_i's texel frame, like ICP's
  bool determined = false;  // false: too little of B_i inside the photo; identity
  int dof = 0;              // 3: rotation and shift; 1: shift across one edge direction only
  size_t samples = 0;
  bool weak_edges_dropped = false;
  bool single_edge_held = false;  // single_edge_max_shift: the motion found was not taken
  Rigid2 held;                    // that motion (identity unless single_edge_held)
  std::vector<double> contrast;   // per boundary edge seen: mean gradient across it / the photo's
  double score_identity = 0, score = 0;  // mean |gradient . normal| along B_i
};

// The gradient the registration scores: Gaussian (sigma 1 px), then Sobel / 8, of an 8-bit
// image; `mean`: its mean magnitude over `inside` (empty: the whole image), the scale below
// which an edge is noise.
struct EdgeGradient {
  cv::Mat gx, gy;  // CV_32F
  double mean = 0;
};
EdgeGradient ComputeEdgeGradient(const cv::Mat& gray, const cv::Mat& inside = {});
// The magnitude of ComputeEdgeGradient(gray) over `rect` of the image alone, the same values,
// made in bands of rows with the filters' reach around each: 4 bytes a pixel of `rect` instead
// of 16 of the whole image.
cv::Mat EdgeMagnitude(const cv::Mat& gray, const cv::Rect& rect);
// ComputeEdgeGradient(gray, inside).mean, made a block of rows at a time: to the bit where
// `inside` is given (cv::mean sums a masked image in row order, as this does).
double MeanEdgeMagnitude(const cv::Mat& gray, const cv::Mat& inside);
// Bilinear lookup in a CV_32F image whose top-left pixel is `origin` of a larger one, at that
// larger image's OpenCV index coordinates, x in [origin.x, origin.x + cols - 1), y likewise.
// Inline: the registration and the pose refinement read millions of them.
inline double BilinearAt(const cv::Mat& image, const cv::Point& origin, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  const float* r0 = image.ptr<float>(y0 - origin.y) + (x0 - origin.x);
  const float* r1 = image.ptr<float>(y0 + 1 - origin.y) + (x0 - origin.x);
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}
inline double BilinearAt(const cv::Mat& image, double x, double y) {
  return BilinearAt(image, cv::Point(0, 0), x, y);
}

// `gray`: the projection (8-bit); `inside`: where it holds photo pixels (non-zero); `visible`:
// where the photo sees the plane itself (samples of B_i need it within a few pixels: elsewhere
// the projection shows an occluder). The gradient is made only where the search reads it (a
// band along B_i); the result is that of the overload below on ComputeEdgeGradient(gray, inside).
EdgeRegistration RegisterToBoundaryEdges(const cv::Mat& gray, const cv::Mat& inside,
                                         const cv::Mat& visible,
                                         const std::vector<BoundaryEdge>& boundary,
                                         const EdgeRegistrationOptions& options);
// The same on a gradient already computed (ComputeEdgeGradient(gray, inside)).
EdgeRegistration RegisterToBoundaryEdges(const EdgeGradient& gradient, const cv::Mat& inside,
                                         const cv::Mat& visible,
                                         const std::vector<BoundaryEdge>& boundary,
                                         const EdgeRegistrationOptions& options);

}  // namespace twintex
