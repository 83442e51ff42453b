// The inpainting stage of the pipeline (§5.3): a plane texture's texels inside its polygon that
// no selected photo observed, filled from the observed ones.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>

#include "twintex/core/plane_texture.h"
#include "twintex/inpaint/inpaint.h"

namespace twintex {

// Fills `texture` in place (image, and `inpainted` marks the texels filled). Returns the
// report: backend, texels filled, the crop it was filled in (none: the whole texture), the
// principal directions used (found over the whole texture), seconds.
nlohmann::json InpaintPlaneTexture(PlaneTexture* texture, const InpaintOptions& options);

// Where the holes are few and small: the box of `hole` grown by `reach` texels on every side,
// when that covers at most a quarter of the texture and holds at least four known texels
// (`known`) for each hole texel; else none (fill from the whole texture).
std::optional<cv::Rect> HoleCrop(const cv::Mat& hole, const cv::Mat& known, int reach);

}  // namespace twintex
