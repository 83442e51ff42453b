// Occluders the proxy does not model (trees, street furniture, parked cars, protruding parts):
// where the candidates of a plane disagree about a texel's colour, the views whose colour is
// far from the consensus see something in front of the plane there. Not in the paper, which
// relies on view selection's smooth term (§4) and inpainting; this is a per-texel version of
// the photo-consistency check of Waechter et al. 2014 (docs/view_selection.md).
#pragma once

#include <string>

#include "twintex/views/projected_image.h"

namespace twintex {

struct OccluderOptions {
  bool enabled = true;    // views.occluders
  int cell = 8;           // views.occluder_cell: texels per cell (colours are cell means)
  double threshold = 80;  // views.occluder_threshold: RGB distance (0-255) from consensus
  int min_agreeing = 3;   // views.occluder_min_agreeing: candidates at the consensus
  // views.occluder_min_cells: a disagreement narrower than this many cells (morphological
  // opening of a candidate's outlier cells) is misregistration along an edge, not an occluder.
  int min_cells = 3;
  std::string Check() const;
};

struct OccluderReport {
  size_t cells = 0;          // cells where a consensus was reached
  size_t flagged_cells = 0;  // (candidate, cell) pairs far from the consensus, after the opening
  size_t pair_cells = 0;     // cells two candidates see and disagree on, decided by colour rarity
  double removed_fraction = 0;  // texels taken from the candidates' masks, of their total
};

// Per cell, the consensus colour of the candidates that see it (the densest mode of their
// exposure-normalised mean colours) and how many agree with it (within `threshold`). Where
// at least `min_agreeing` and more than half agree, a candidate farther than `threshold`
// sees an occluder: those texels (grown by half a cell) leave its mask and go to
// ProjectedImage::occluded, but only where another candidate sees the texel unoccluded, so
// that nothing becomes unobserved. Where only two candidates see a cell and they disagree, the
// one whose colour is rare among the colours the candidates agree on elsewhere on the plane is
// the one that sees the occluder (a tree in front of a wall two photos see). Run before
// SelectViews.
OccluderReport MaskOccluders(PlaneCandidates* candidates, const OccluderOptions& options);

}  // namespace twintex
