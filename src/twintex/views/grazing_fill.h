// Photo texture for what view selection leaves unseen (not in the paper). §4 selects views by
// the texels they see at up to 75 deg; a texel that no selected view saw, but that some
// candidate sees unoccluded at up to views.max_grazing_angle_deg (ground photographed from the
// ground is seen at 75-88 deg), is taken from the candidate that resolves it best instead of
// being inpainted (§5.3 is for what no photo sees).
#pragma once

#include "twintex/core/plane_texture.h"
#include "twintex/views/projected_image.h"

namespace twintex {

struct GrazingFillReport {
  double filled_fraction = 0;  // of the plane's region
  int photos = 0;              // candidates that gave texels
};

// Fills the texels of `texture` inside its region that it has not observed. `texture` may have
// had `margin` texels cropped from each side of the candidates' raster (CropMargin). Per texel,
// the candidate with the highest ProjectedImage::resolution there whose Grazing() mask holds it
// (and no occluder hides it) gives the colour, scaled per channel by the gain that matches the
// candidate to the texture where it sees already textured texels.
GrazingFillReport FillFromGrazingViews(PlaneTexture* texture, const PlaneCandidates& candidates,
                                       int margin);

}  // namespace twintex
