// The inpainting stage of the pipeline (§5.3): a plane texture's texels inside its polygon that
// no selected photo observed, filled from the observed ones.
#pragma once

#include <nlohmann/json.hpp>

#include "twintex/core/plane_texture.h"
#include "twintex/inpaint/inpaint.h"

namespace twintex {

// Fills `texture` in place (image, and `inpainted` marks the texels filled). Returns the
// report: backend, texels filled, the principal directions used, seconds.
nlohmann::json InpaintPlaneTexture(PlaneTexture* texture, const InpaintOptions& options);

}  // namespace twintex
