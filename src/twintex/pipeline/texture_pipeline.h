// The pipeline of `twintex texture` as library steps (the CLI keeps argument parsing, the
// output folder and the recipe): PrepareScene (planes, occlusion structure, resolved view
// options, refined poses), then TexturePlane per plane, deterministic and callable alone:
// candidates and view selection (§4), the overlay or line-guided stitching where it agrees
// better with the photos (§5.1-5.2), photo texture for grazing texels, inpainting (§5.3).
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "twintex/core/plane_texture.h"
#include "twintex/pipeline/texture_config.h"
#include "twintex/planes/plane.h"
#include "twintex/scene/photo_cache.h"
#include "twintex/scene/ray_caster.h"
#include "twintex/scene/scene.h"
#include "twintex/stitch/pose_refinement.h"

namespace twintex {

// What every plane's texturing reads.
struct PreparedScene {
  const Scene* scene = nullptr;  // its poses refined in place by RefineScenePoses
  std::vector<Plane> planes;
  std::unique_ptr<RayCaster> occluders;  // the proxy, and the occluder mesh when given
  double scene_scale = 0;                // the proxy's bounding-box diagonal
  Eigen::Vector3d up;                    // the scene's up: config.up, else EstimateUp
  std::vector<bool> excluded;            // per view: never used (held out)
  std::vector<bool> refined;             // per view: pose refined to the proxy's edges
  std::vector<PoseRefinement> poses;
  // Per plane: the fraction of its boundary edges' length, over the photos that show a clear
  // edge there, that lies within 1 px of where each photo's pose puts it (pose refinement's
  // verification); NaN where no photo gave such evidence (or poses were not refined).
  std::vector<double> boundary_agreement;
  ViewOptions view_options;  // config.views with the stitching margin and the atlas's limit
  // Admits planes side by side while their working sets fit (the run's memory budget); none:
  // no gate.
  MemoryGate* memory_gate = nullptr;
};

// Planes of the proxy, the occlusion structure (proxy plus `occluder_mesh`, world
// coordinates as the scene's inputs), the view options the planes use. `scene` must have a mesh
// and outlive the result.
PreparedScene PrepareScene(const Scene& scene, const PolygonMesh* occluder_mesh,
                           std::vector<bool> excluded, const TextureConfig& config);

// Each photo's orientation to the proxy's edges where the stitching and pose options ask for it
// (not in the paper: stitch/pose_refinement); updates `scene`'s poses and `prepared.refined`.
void RefineScenePoses(Scene* scene, PreparedScene* prepared, PhotoCache* photos,
                      const TextureConfig& config);

// The order in which to texture `plane_indices` (positions into it): the largest plane first,
// then each next the one that shares the most candidate photos with the last `in_flight`
// planes (ties: the larger), so that the photo cache serves consecutive planes. On the
// synthetic block with the default budget, largest first decoded 2871 photos where 278 do
// with every photo kept. `views_in_order`, when given, gets each plane's candidate views in that
// order (PhotoCache::SetSchedule).
std::vector<size_t> PhotoSharingOrder(const PreparedScene& prepared,
                                      const std::vector<size_t>& plane_indices, size_t in_flight,
                                      std::vector<std::vector<size_t>>* views_in_order = nullptr);

// Whether stitching (§5.2) may run on the plane: where the photos show its boundary edges
// where the proxy puts them (PreparedScene::boundary_agreement at least
// stitch.min_boundary_agreement), or where there is no evidence either way. Stitching pulls the
// selected views onto B_i; where the photos see the building's edges elsewhere (a modelled
// proxy off by decimetres), the pull moves the texture away from where every other photo sees
// it, and the guard refuses the result on every such plane of the real scenes (not in the paper).
bool BoundaryConfirmed(const PreparedScene& prepared, size_t plane_index,
                       const StitchOptions& options);

struct PlaneResult {
  PlaneTexture texture;   // empty image when no photo sees the plane
  nlohmann::json report;  // the plane's entry of report.json
  bool photo_textured() const { return !texture.image.empty(); }
};

// Textures plane `plane_index` of `prepared`. With a `debug_dir`, writes the plane's pictures
// there (candidates' coverage, selection order, occluders, texture, stitching's figures).
// Safe to call from parallel tasks: waiting for the memory gate, a thread runs only this
// plane's own parallel work (never another plane that would wait behind it).
PlaneResult TexturePlane(const PreparedScene& prepared, size_t plane_index,
                         const TextureConfig& config, PhotoCache* photos,
                         const std::filesystem::path& debug_dir = {});

}  // namespace twintex
