// The adaptive mesh of line-guided texture warping (paper §5.2, "Texture warping"): a
// constrained Delaunay triangulation whose constraint edges are the LoL1 segments, deformed by
// minimising E = λa Ea + λl El + λr Er (Eq. 5) with conjugate gradient, then repaired and used
// to warp pixels triangle by triangle with affine maps.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "twintex/lines/line_segment.h"

namespace twintex {

struct WarpOptions {
  double lambda_align = 0.5;      // warp.lambda_align (λa)
  double lambda_preserve = 0.5;   // warp.lambda_preserve (λl)
  double lambda_regular = 0.025;  // warp.lambda_regular (λr)
  // Beyond the paper: λs Σ_edges |ΔV_i - ΔV_j|², so that vertices off the matched lines follow
  // them instead of staying put (the paper's Er alone shears the triangles next to a moved line).
  double lambda_smooth = 0.02;  // warp.lambda_smooth
  int max_cg_iterations = 2000;
  double cg_tolerance = 1e-8;
  int repair_rounds = 20;
  std::string Check() const;
};

struct AdaptiveMesh {
  std::vector<Eigen::Vector2d> vertices;  // V (rest positions)
  std::vector<Eigen::Vector2d> offsets;   // ΔV, zero until solved
  std::vector<std::array<int, 3>> triangles;
  std::vector<std::vector<int>> line_vertices;  // per input line: its vertices in order along it
  Eigen::Vector2d Deformed(int v) const { return vertices[v] + offsets[v]; }
};

// CDT of the image rectangle [0,w] x [0,h] (corners inserted) with `lines`, clipped to it, as
// constraints; intersections become vertices. Lines shorter than 1 px after clipping keep an
// empty vertex list.
AdaptiveMesh BuildAdaptiveMesh(const LineSet& lines, const cv::Size& size);

// A target line (index into the mesh's lines) to be aligned with a reference line.
struct LineMatch {
  int line = -1;
  LineSegment reference;
};

struct WarpReport {
  double energy_before = 0, energy_after = 0;
  double alignment_rms_before = 0, alignment_rms_after = 0;  // px, matched end points to lines
  int cg_iterations = 0;
  size_t foldovers_found = 0, foldovers_left = 0;
};

// Solves for ΔV (Eq. 5) and repairs fold-overs (triangles that flip or collapse): the offsets
// of their vertices are halved until none is left or repair_rounds pass.
WarpReport SolveWarp(const std::vector<LineMatch>& matches, const WarpOptions& options,
                     AdaptiveMesh* mesh);

// For every output pixel (CV_32FC2), the continuous position in the mesh's rest frame it comes
// from (the inverse of the per-triangle affine maps); (-1e6, -1e6) where no triangle covers it.
// `rows`: only those output rows (the map's row 0 is rows.start), so that a large plane is
// warped band by band.
cv::Mat InverseWarpMap(const AdaptiveMesh& mesh, const cv::Size& output,
                       cv::Range rows = cv::Range::all());

}  // namespace twintex
