// Plane textures and texture atlases: the selected projections overlaid per plane (the paper's
// "after view selection" result, §4), packed into atlases with UVs for the proxy.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "twintex/core/plane_texture.h"
#include "twintex/core/textured_model.h"
#include "twintex/planes/plane.h"
#include "twintex/views/view_selection.h"

namespace twintex {

// The plane's texture from its candidates' projections. select.compose "order": the selected
// ones in reverse selection order (the first selected ends on top, the paper's overlay, §4);
// "frontal": each texel from the candidate that sees it most frontally among those whose
// resolution there is at least select.compose_min_resolution of the finest's, the selected
// ones first on ties (views/texel_source).
PlaneTexture ComposeOverlay(const Plane& plane, const PlaneCandidates& candidates,
                            const Selection& selection, const SelectOptions& options = {});

struct AtlasOptions {
  int max_texture_size = 8192;  // atlas page size limit
  int padding = 4;              // texels of dilated colour around each plane texture
  std::string Check() const;
};

// Packs the plane textures into pages (stb_rect_pack), fills texels no view saw and the padding
// with the nearest observed colour (inpainting is #6), and returns the proxy with UVs.
// `mesh` is the proxy in the local frame, `origin` its world origin.
TexturedModel PackAtlases(const PolygonMesh& mesh, const std::vector<Plane>& planes,
                          const std::vector<PlaneTexture>& textures, const Eigen::Vector3d& origin,
                          const AtlasOptions& options);

}  // namespace twintex
