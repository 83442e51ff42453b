// Planes that no photo sees (beyond the paper; its stress test leaves none such): a texture
// synthesised from the most similar textured plane (the nearest orientation, then the largest
// area), tiled by whole periods of its dominant repetitions (patch_offsets) and anchored at the
// bottom so that ground floors meet the ground. A stand-in, not a reconstruction: report.json
// marks such planes (`inpaint.synthesized_from`).
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "twintex/core/plane_texture.h"
#include "twintex/planes/plane.h"

namespace twintex {

// Index into `textures` of the texture to synthesise `plane` from (the same orientation within
// about 25 degrees), or -1 when none.
int SiblingTexture(const Plane& plane, const std::vector<const Plane*>& planes,
                   const std::vector<const PlaneTexture*>& textures);

// What an unseen plane copies from its sibling: the sibling's filled part (its region's bounding
// box) resampled to `texel`, repeated by `width` x `height` texels (whole periods of its
// dominant repetitions where found, else the whole source). The repetitions are looked for only
// where a target of `largest_target` texels could need them (larger than half the source).
struct SiblingTile {
  cv::Mat source;
  int width = 0, height = 0;
  int period_x = 0, period_y = 0;  // 0: no repetition found, or none looked for, that way
};
SiblingTile MakeSiblingTile(const PlaneTexture& sibling, double texel, cv::Size largest_target);

// `plane` tiled with `tile` at `texel` (the sibling's, or coarser to fit max_size), anchored at
// the bottom, every texel of its region marked inpainted. `report` gets the figures.
PlaneTexture TileUnseenPlane(const Plane& plane, const SiblingTile& tile, double texel,
                             int sibling_id, int max_size, nlohmann::json* report);

// The texture of `plane` at the sibling's texel size (at most `max_size` texels a side), every
// texel of its region marked inpainted. `report` gets the figures.
PlaneTexture SynthesizeUnseenPlane(const Plane& plane, const PlaneTexture& sibling, int sibling_id,
                                   int max_size, nlohmann::json* report);

// Without a sibling: the plane in one colour (the mean of the photos' texels on all planes).
PlaneTexture FlatUnseenPlane(const Plane& plane, const cv::Scalar& colour, double texel,
                             int max_size, nlohmann::json* report);

// The texture of a plane no photo sees: synthesised from its sibling among `planes` /
// `textures` (all non-empty), or flat in the mean colour of their observed texels, at the
// largest texel size among them when flat. `report` gets the figures.
PlaneTexture TextureUnseenPlane(const Plane& plane, const std::vector<const Plane*>& planes,
                                const std::vector<const PlaneTexture*>& textures, int max_size,
                                nlohmann::json* report);

// TextureUnseenPlane for each of `unseen`, in parallel, each sibling's tile made once; `reports`
// gets one entry per unseen plane.
std::vector<PlaneTexture> TextureUnseenPlanes(const std::vector<const Plane*>& unseen,
                                              const std::vector<const Plane*>& planes,
                                              const std::vector<const PlaneTexture*>& textures,
                                              int max_size, std::vector<nlohmann::json>* reports);

}  // namespace twintex
