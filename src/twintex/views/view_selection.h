// Greedy plane-oriented view selection (paper §4, Eqs. 1-4).
#pragma once

#include <string>
#include <vector>

#include "twintex/views/projected_image.h"

namespace twintex {

struct SelectOptions {
  double lambda_gradient = 0.90;     // λg
  double lambda_consistency = 0.10;  // λc
  double lambda_persp = 0.2;         // λp
  double lambda_smooth = 0.05;       // λs
  double tau = 0.01;                 // stop when the unobserved fraction of the seen area < τ
  int consistency_cell = 16;         // texels per cell of the photo-consistency term
  // select.resolution, how G measures a view's resolution: sampling (ours: the view's pixels
  // per metre on the plane, 1 / ProjectedImage::gsd) or gradient (the paper's: the mean
  // gradient magnitude of the projected region).
  enum class Resolution { kSampling, kGradient };
  Resolution resolution = Resolution::kSampling;
  // select.compose, which views give a texel that several see: blend (ours: the mean of the
  // candidates within compose_min_resolution of the finest there, weighted by the cosine of
  // the angle they see it at), frontal (ours: of those, the one that sees it most frontally)
  // or order (the paper's overlay of the selected views, the first selected on top, §4). The
  // proxy flattens relief and is off by decimetres; a texel's misplacement in other views
  // grows with the tangent of the angle its photo saw it at (views/texel_source.h,
  // docs/view_selection.md).
  enum class Compose { kFrontal, kOrder, kBlend };
  Compose compose = Compose::kBlend;
  double compose_min_resolution = 0.5;  // of the finest view's pixels per metre at the texel
  // select.blend_feather: texels over which a view's weight in the blend rises from the edge
  // of what it sees (no seam where a view ends).
  double blend_feather = 8;
  std::string Check() const;
};

// The Q terms of one selected view at the iteration it was chosen.
struct SelectionStep {
  size_t candidate = 0;  // index into PlaneCandidates::images
  double q = 0, q_photo = 0, q_persp = 0, q_smooth = 0;
  double gradient = 0, consistency = 0, incremental = 0;  // G, C (normalised), A_inc / A_unobs
  double coverage_after = 0;  // fraction of the plane observed by the views selected so far
};

struct Selection {
  std::vector<SelectionStep> steps;  // in selection order
  double coverage_candidates = 0;    // fraction of the plane seen by any candidate
  std::vector<double> gradient;      // G of every candidate (normalised), for the report
};

// Q = Q_photo + λp Q_persp, Q_photo = [λg G + λc C] A_inc / A_unobs + λs Q_smooth (§4).
// G and C are normalised to [0, 1] over the candidates (docs/view_selection.md).
Selection SelectViews(const PlaneCandidates& candidates, const SelectOptions& options);

}  // namespace twintex
