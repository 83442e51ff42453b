#include "twintex/pipeline/texture_pipeline.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "twintex/atlas/atlas.h"
#include "twintex/core/step_clock.h"
#include "twintex/inpaint/inpaint_plane.h"
#include "twintex/stitch/stitch_guard.h"
#include "twintex/stitch/stitch_plane.h"
#include "twintex/views/grazing_fill.h"
#include "twintex/views/occluders.h"
#include "twintex/views/texel_source.h"
#include "twintex/views/view_selection.h"

namespace twintex {
namespace fs = std::filesystem;
namespace {

void WriteDebugPictures(const fs::path& dir, const Plane& plane, const PlaneCandidates& c,
                        const Selection& s, const SelectOptions& o, const PlaneTexture& t) {
  const PlaneTexture overlay =
      ComposeOverlay(plane, c, s, o);  // the candidates' raster (margin included)
  fs::create_directories(dir);
  // Candidate coverage: how many candidates see each texel.
  cv::Mat count(c.region.size(), CV_32F, cv::Scalar(0));
  for (const auto& p : c.images) {
    cv::Mat part = count(p.Roi());
    cv::add(part, 1.0f, part, p.mask);
  }
  const cv::Rect whole(0, 0, c.raster.width, c.raster.height);
  double mx = 1;
  cv::minMaxLoc(count, nullptr, &mx);
  cv::Mat heat;
  count.convertTo(heat, CV_8U, 255.0 / std::max(mx, 1.0));
  cv::applyColorMap(heat, heat, cv::COLORMAP_VIRIDIS);
  heat.setTo(cv::Scalar::all(0), c.region == 0);
  cv::imwrite((dir / fmt::format("plane_{:03d}_candidates.png", plane.id)).string(), heat);
  // Selection order (like the paper's Fig. 7): the texture tinted by the view that gave it.
  cv::Mat order = overlay.image.clone();
  const cv::Scalar colours[] = {{60, 60, 230},  {60, 200, 60},  {230, 120, 40},  {40, 200, 230},
                                {200, 60, 200}, {200, 200, 60}, {120, 120, 120}, {20, 120, 250}};
  cv::Mat done(c.region.size(), CV_8UC1, cv::Scalar(0));
  for (size_t k = 0; k < s.steps.size(); ++k) {
    const ProjectedImage& p = c.images[s.steps[k].candidate];
    const cv::Mat m = PlacedOn(p.mask, p.offset, whole) & ~done;
    cv::Mat tint(order.size(), CV_8UC3, colours[k % 8]);
    cv::Mat blended;
    cv::addWeighted(order, 0.55, tint, 0.45, 0, blended);
    blended.copyTo(order, m);
    done |= m;
    cv::Moments mo = cv::moments(m, true);
    if (mo.m00 > 0)
      cv::putText(order, std::to_string(k + 1), {int(mo.m10 / mo.m00), int(mo.m01 / mo.m00)},
                  cv::FONT_HERSHEY_SIMPLEX, std::max(0.6, order.cols / 400.0), cv::Scalar::all(255),
                  2);
  }
  cv::imwrite((dir / fmt::format("plane_{:03d}_selection.png", plane.id)).string(), order);
  // The occluder check (views/occluders): where a selected view lost texels to it, what that
  // view saw there (tinted magenta) over the composite the others give.
  cv::Mat hidden = overlay.image.clone(), shown(c.region.size(), CV_8UC1, cv::Scalar(0));
  for (const SelectionStep& st : s.steps) {
    const ProjectedImage& p = c.images[st.candidate];
    if (p.occluded.empty()) continue;
    const cv::Mat m = PlacedOn(p.occluded, p.offset, whole) & ~shown;
    cv::Mat blended;
    cv::addWeighted(PlacedOn(p.image, p.offset, whole), 0.5,
                    cv::Mat(hidden.size(), CV_8UC3, cv::Scalar(255, 0, 255)), 0.5, 0, blended);
    blended.copyTo(hidden, m);
    shown |= m;
  }
  cv::imwrite((dir / fmt::format("plane_{:03d}_occluders.png", plane.id)).string(), hidden);
  // Seams (§5.2's graph cut, or the overlay's boundaries): where neighbouring texels come from
  // different photos, in yellow over the final texture.
  if (!t.source.empty()) {
    cv::Mat seam(t.source.size(), CV_8UC1, cv::Scalar(0));
    for (int y = 0; y < t.source.rows; ++y)
      for (int x = 0; x < t.source.cols; ++x) {
        const int16_t here = t.source.at<int16_t>(y, x);
        if (here < 0) continue;
        const bool right = x + 1 < t.source.cols && t.source.at<int16_t>(y, x + 1) >= 0 &&
                           t.source.at<int16_t>(y, x + 1) != here;
        const bool below = y + 1 < t.source.rows && t.source.at<int16_t>(y + 1, x) >= 0 &&
                           t.source.at<int16_t>(y + 1, x) != here;
        if (right || below) seam.at<uchar>(y, x) = 255;
      }
    const int width = std::max(1, std::max(seam.cols, seam.rows) / 400);
    if (width > 1) cv::dilate(seam, seam, cv::Mat::ones(width, width, CV_8U));
    cv::Mat seams = t.image.clone();
    seams.setTo(cv::Scalar(0, 230, 255), seam);
    cv::imwrite((dir / fmt::format("plane_{:03d}_seams.png", plane.id)).string(), seams);
  }
  // What inpainting filled (§5.3), tinted cyan.
  if (!t.inpainted.empty() && cv::countNonZero(t.inpainted) > 0) {
    cv::Mat filled = t.image.clone(), blended;
    cv::addWeighted(t.image, 0.5, cv::Mat(t.image.size(), CV_8UC3, cv::Scalar(255, 255, 0)), 0.5, 0,
                    blended);
    blended.copyTo(filled, t.inpainted);
    cv::imwrite((dir / fmt::format("plane_{:03d}_inpainted.png", plane.id)).string(), filled);
  }
  cv::imwrite((dir / fmt::format("plane_{:03d}_texture.png", plane.id)).string(), t.image);
}

}  // namespace

PreparedScene PrepareScene(const Scene& scene, const PolygonMesh* occluder_mesh,
                           std::vector<bool> excluded, const TextureConfig& config) {
  PreparedScene p;
  p.scene = &scene;
  p.up = config.up.isZero() ? EstimateUp(scene) : config.up.normalized();
  p.planes = SegmentPlanes(*scene.mesh, p.up, config.planes);
  PolygonMesh occluding = *scene.mesh;
  if (occluder_mesh) {
    const uint32_t base = static_cast<uint32_t>(occluding.vertices.size());
    for (const Eigen::Vector3d& x : occluder_mesh->vertices)
      occluding.vertices.push_back(x - scene.origin);
    for (size_t f = 0; f < occluder_mesh->NumFaces(); ++f) {
      std::vector<uint32_t> ids;
      for (uint32_t v : occluder_mesh->Face(f)) ids.push_back(base + v);
      occluding.AddFace(ids);
    }
  }
  p.occluders = std::make_unique<RayCaster>(occluding);
  p.scene_scale = scene.mesh->Bounds().Diagonal();
  p.excluded = std::move(excluded);
  p.refined.assign(scene.views.size(), false);
  p.boundary_agreement.assign(p.planes.size(), std::numeric_limits<double>::quiet_NaN());
  p.view_options = config.views;
  p.view_options.margin_fraction = config.stitch.enabled ? config.stitch.margin_fraction : 0;
  p.view_options.stitching = config.stitch.enabled;
  p.view_options.compose_min_resolution = config.select.compose != SelectOptions::Compose::kOrder
                                              ? config.select.compose_min_resolution
                                              : 1.0;
  p.view_options.max_texture_size =
      std::min(p.view_options.max_texture_size, config.atlas.max_texture_size) -
      2 * config.atlas.padding;
  return p;
}

void RefineScenePoses(Scene* scene, PreparedScene* prepared, PhotoCache* photos,
                      const TextureConfig& config) {
  if (!config.stitch.enabled || !config.poses.enabled) return;
  prepared->poses = RefinePoses(scene, prepared->planes, *prepared->occluders, prepared->excluded,
                                photos, config.stitch.edges, config.poses);
  std::vector<double> informative(prepared->planes.size(), 0), agreeing(informative);
  for (const PoseRefinement& p : prepared->poses) {
    if (p.accepted) prepared->refined[p.view_index] = true;
    for (const PoseRefinement::PlaneEdges& e : p.plane_edges)
      informative[e.plane] += e.informative, agreeing[e.plane] += e.agreeing;
  }
  for (size_t i = 0; i < informative.size(); ++i)
    if (informative[i] > 0) prepared->boundary_agreement[i] = agreeing[i] / informative[i];
}

std::vector<size_t> PhotoSharingOrder(const PreparedScene& prepared,
                                      const std::vector<size_t>& plane_indices, size_t in_flight,
                                      std::vector<std::vector<size_t>>* views_in_order) {
  const size_t n = plane_indices.size();
  std::vector<std::vector<size_t>> views(n);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    views[i] = CandidateViews(prepared.planes[plane_indices[i]], *prepared.scene, prepared.excluded,
                              prepared.scene_scale, prepared.view_options);
  });
  std::vector<size_t> order;
  std::vector<char> done(n, 0);
  // How many of the last `in_flight` planes' photos each view is (a count per view).
  std::vector<int> recent(prepared.scene->views.size(), 0);
  auto area = [&](size_t i) { return prepared.planes[plane_indices[i]].area; };
  while (order.size() < n) {
    size_t best = n;
    long best_shared = -1;
    for (size_t i = 0; i < n; ++i) {
      if (done[i]) continue;
      long shared = 0;
      if (!order.empty())
        for (size_t v : views[i]) shared += recent[v] > 0;
      if (shared > best_shared || (shared == best_shared && area(i) > area(best)))
        best = i, best_shared = shared;
    }
    done[best] = 1;
    order.push_back(best);
    for (size_t v : views[best]) ++recent[v];
    if (order.size() > std::max<size_t>(1, in_flight))
      for (size_t v : views[order[order.size() - 1 - std::max<size_t>(1, in_flight)]]) --recent[v];
  }
  if (views_in_order) {
    views_in_order->clear();
    for (size_t i : order) views_in_order->push_back(std::move(views[i]));
  }
  return order;
}

namespace {

// Each texel's view as its place in §4's selection order (PlaneTexture::selection_rank), from
// the texel sources the overlay or the stitching left.
cv::Mat SelectionRank(const PlaneTexture& t, const Selection& selection) {
  if (t.source.empty()) return {};
  std::vector<uchar> rank_of;  // by candidate index
  for (size_t k = 0; k < selection.steps.size(); ++k) {
    const size_t j = static_cast<size_t>(selection.steps[k].candidate);
    if (rank_of.size() <= j) rank_of.resize(j + 1, PlaneTexture::kGrazingRank);
    rank_of[j] = static_cast<uchar>(std::min<size_t>(k + 1, PlaneTexture::kGrazingRank - 1));
  }
  cv::Mat rank(t.source.size(), CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < rank.rows; ++y) {
    const int16_t* from = t.source.ptr<int16_t>(y);
    uchar* to = rank.ptr<uchar>(y);
    for (int x = 0; x < rank.cols; ++x)
      if (from[x] >= 0)
        to[x] = size_t(from[x]) < rank_of.size() ? rank_of[from[x]] : PlaneTexture::kGrazingRank;
  }
  return rank;
}

// PreparedScene::boundary_agreement of a plane; NaN where it has none (or none was computed).
double BoundaryAgreement(const PreparedScene& prepared, size_t plane_index) {
  return prepared.boundary_agreement.empty() ? std::numeric_limits<double>::quiet_NaN()
                                             : prepared.boundary_agreement.at(plane_index);
}

// TexturePlane once the plane's candidates are projected.
// `boundary_confirmed`: stitching may run (BoundaryConfirmed).
PlaneResult TextureFromCandidates(const PreparedScene& prepared, size_t plane_index,
                                  PlaneCandidates& candidates, const TextureConfig& config,
                                  bool boundary_confirmed, PhotoCache* photos,
                                  const fs::path& debug_dir, nlohmann::json* seconds) {
  const Plane& plane = prepared.planes.at(plane_index);
  StepClock clock([seconds](const char* step, double t) { (*seconds)[step] = t; });
  for (ProjectedImage& p : candidates.images) p.pose_refined = prepared.refined[p.view_index];
  const OccluderReport hidden = MaskOccluders(&candidates, config.occluders);
  clock.Lap("occluders");
  const Selection selection = SelectViews(candidates, config.select);
  clock.Lap("selection");
  nlohmann::json r = {{"id", plane.id},
                      {"area", plane.area},
                      {"normal", {plane.normal.x(), plane.normal.y(), plane.normal.z()}},
                      {"faces", plane.faces.size()},
                      {"candidates", candidates.images.size()},
                      {"coverage_candidates", selection.coverage_candidates},
                      {"occluders",
                       {{"enabled", config.occluders.enabled},
                        {"cells", hidden.cells},
                        {"flagged_cells", hidden.flagged_cells},
                        {"two_view_cells", hidden.pair_cells},
                        {"removed_fraction", hidden.removed_fraction}}},
                      {"texel_size", candidates.raster.texel},
                      {"texel_limited_by", candidates.texel_limit},
                      {"texture_size",
                       {candidates.raster.width - 2 * candidates.margin,
                        candidates.raster.height - 2 * candidates.margin}}};
  r["estimated_memory_mb"] = double(candidates.estimated_bytes) / (1 << 20);
  // A texel coarsened, stitching left out or candidates thinned to fit depends on the cap (the
  // resume cache checks it).
  if (candidates.stitch_skipped) r["stitch_skipped"] = "memory";
  if (!boundary_confirmed) r["stitch_skipped"] = "boundary_unconfirmed";
  if (const double a = BoundaryAgreement(prepared, plane_index); !std::isnan(a))
    r["boundary_agreement"] = a;
  if (candidates.views_per_cell) r["views_per_cell_limit"] = candidates.views_per_cell;
  if (candidates.texel_limit == "memory" || candidates.stitch_skipped || candidates.views_per_cell)
    r["memory_cap_mb"] = prepared.view_options.max_plane_memory_mb;
  double coverage = 0;
  for (const auto& st : selection.steps) {
    const ProjectedImage& p = candidates.images[st.candidate];
    r["selected"].push_back({{"view", p.name},
                             {"Q", st.q},
                             {"Q_photo", st.q_photo},
                             {"Q_persp", st.q_persp},
                             {"Q_smooth", st.q_smooth},
                             {"G", st.gradient},
                             {"C", st.consistency},
                             {"A_inc_over_A_unobs", st.incremental},
                             {"coverage_after", st.coverage_after}});
    coverage = st.coverage_after;
  }
  r["coverage_selected"] = coverage;
  // The polygon's texels (the margin lies outside it): the denominator of the
  // fractions below.
  const double region_texels = std::max(1, cv::countNonZero(candidates.region));
  for (size_t j = 0; j < candidates.images.size(); ++j) {
    const ProjectedImage& p = candidates.images[j];
    const double strict = cv::countNonZero(p.mask);
    r["candidate_views"].push_back(
        {{"view", p.name},
         {"angle_deg",
          std::acos(std::clamp(-p.direction.dot(plane.normal), -1.0, 1.0)) * 180 / M_PI},
         {"gsd", p.gsd},
         {"seen_fraction", strict / region_texels},
         {"visible_fraction", p.visible_fraction},
         {"G", selection.gradient.empty() ? 0.0 : selection.gradient[j]}});
  }
  // §4's overlay, and §5.2's stitching where it agrees better with the photos that
  // did not give the texels (stitch/stitch_guard). The guard holds the stitched texture against
  // the frontal overlay: a blend holds every photo that sees a texel well, and would leave the
  // guard no photo that did not give it.
  const bool stitch = !selection.steps.empty() && config.stitch.enabled && boundary_confirmed &&
                      !candidates.stitch_skipped;
  if (!stitch && debug_dir.empty()) {
    // Where a candidate's grazing texels are its mask's, its occluded texels are out of both
    // already: only stitching (which grows the masks) and the debug pictures read them again.
    // Let them go before the overlay adds its own memory (a byte a texel of each candidate).
    for (ProjectedImage& p : candidates.images)
      if (p.grazing.empty()) p.occluded.release();
  }
  SelectOptions overlay_options = config.select;
  if (stitch && overlay_options.compose == SelectOptions::Compose::kBlend)
    overlay_options.compose = SelectOptions::Compose::kFrontal;
  PlaneTexture texture =
      CropMargin(ComposeOverlay(plane, candidates, selection, overlay_options), candidates.margin);
  clock.Lap("overlay");
  bool stitched_kept = false;
  if (stitch) {
    // Stitching warps the selected views beyond what they see (into the margin, across their
    // frame): they are projected over the whole raster.
    size_t grown_bytes = 0;  // what the selected views grew by, held until the candidates go
    for (const SelectionStep& st : selection.steps) {
      ProjectedImage& view = candidates.images[st.candidate];
      const size_t before = view.Bytes();
      ProjectOverRaster(&view, candidates, photos);
      const size_t after = view.Bytes();
      grown_bytes += after > before ? after - before : 0;
    }
    clock.Lap("stitch_projection");
    StitchReport stitch_report;
    // The guard's verdict on the warped views alone, before the composition: on the planes it
    // refuses, the composition is most of the stitching's time.
    std::optional<StitchGuardResult> warps_guard;
    WarpedViewsCheck check;
    if (config.stitch.guard.enabled)
      check = [&](const std::vector<cv::Mat>& images,
                  const std::vector<cv::Mat>& masks) -> std::optional<std::string> {
        std::vector<size_t> views;
        for (const SelectionStep& st : selection.steps) views.push_back(st.candidate);
        warps_guard = GuardWarps(candidates, candidates.margin, texture, views, images, masks,
                                 config.stitch.guard);
        if (warps_guard->keep_stitched) return std::nullopt;
        return warps_guard->reason;
      };
    std::optional<PlaneTexture> stitched =
        StitchPlane(plane, candidates, selection, config.stitch, &stitch_report, debug_dir, check);
    r["stitch"] = stitch_report.ToJson();
    if (warps_guard) r["stitch"]["guard_on_warps"] = warps_guard->ToJson();
    clock.Lap("stitch");
    // Where stitching is not kept the plane takes the blend. With two or more selected views
    // the frontal composition holds the blend's texel sources and what it observes
    // (ComposeOverlay): only the colours are blended, in place (nothing reads the frontal
    // colours after the first guard). With one, the frontal composition is that view alone; the
    // blend takes every candidate.
    const bool blend = config.select.compose == SelectOptions::Compose::kBlend;
    auto blend_texture = [&] {
      if (selection.steps.size() >= 2)
        BlendTexelSources(candidates, config.select.compose_min_resolution,
                          config.select.blend_feather, &texture.image, candidates.margin);
      else
        texture = CropMargin(ComposeOverlay(plane, candidates, selection, config.select),
                             candidates.margin);
    };
    if (stitched && config.stitch.guard.enabled) {
      const StitchGuardResult guard =
          GuardStitching(candidates, candidates.margin, *stitched, texture, config.stitch.guard);
      r["stitch"]["guard"] = guard.ToJson();
      if (!guard.keep_stitched) stitched.reset();
    }
    if (blend && (!stitched || config.stitch.guard.enabled)) {
      blend_texture();
      // A stitched plane replaces the blend, not the frontal composition: it must beat that
      // too (its witnesses took part in the blend, which favours the blend).
      if (stitched) {
        const StitchGuardResult against_blend =
            GuardStitching(candidates, candidates.margin, *stitched, texture, config.stitch.guard);
        r["stitch"]["guard_on_blend"] = against_blend.ToJson();
        if (!against_blend.keep_stitched) stitched.reset();
      }
    }
    if (stitched) texture = std::move(*stitched), stitched_kept = true;
    clock.Lap("stitch_guard");
    // Stitching's buffers are gone: a plane waiting at the memory gate may start beside this
    // one's blend and inpainting.
    if (candidates.admitted)
      candidates.admitted->ShrinkTo(candidates.estimated_bytes - candidates.estimated_stitch_bytes +
                                    grown_bytes);
  }
  r["stitched"] = stitched_kept;
  // What no selected photo saw but some candidate sees (up to
  // views.max_grazing_angle_deg): photo texture, not inpainting.
  const GrazingFillReport fill = FillFromGrazingViews(&texture, candidates, candidates.margin);
  r["grazing_fill"] = {{"filled_fraction", fill.filled_fraction}, {"photos", fill.photos}};
  clock.Lap("grazing_fill");
  r["photo_textured_fraction"] =
      cv::countNonZero(texture.observed & texture.region) / region_texels;
  texture.selection_rank = SelectionRank(texture, selection);
  // The candidates' projections are done with (inpainting reads the texture alone), and on a
  // large plane they are the largest part of its memory: let them go before inpainting adds its
  // own. The debug pictures still draw them.
  if (debug_dir.empty()) {
    std::vector<ProjectedImage>().swap(candidates.images);
    if (candidates.admitted) candidates.admitted->ShrinkTo(candidates.estimated_raster_bytes);
  }
  PlaneResult result;
  if (cv::countNonZero(texture.observed) > 0) {
    result.texture = std::move(texture);
    // §5.3: the texels no photo saw.
    if (config.inpaint_enabled) {
      r["inpaint"] = InpaintPlaneTexture(&result.texture, config.inpaint);
      clock.Lap("inpaint");
    }
    if (!debug_dir.empty())
      WriteDebugPictures(debug_dir, plane, candidates, selection, config.select, result.texture);
  } else {
    spdlog::debug("plane {}: no view sees it", plane.id);
  }
  result.report = std::move(r);
  return result;
}

}  // namespace

bool BoundaryConfirmed(const PreparedScene& prepared, size_t plane_index,
                       const StitchOptions& options) {
  const double agreement = BoundaryAgreement(prepared, plane_index);
  return std::isnan(agreement) || agreement >= options.min_boundary_agreement;
}

PlaneResult TexturePlane(const PreparedScene& prepared, size_t plane_index,
                         const TextureConfig& config, PhotoCache* photos,
                         const fs::path& debug_dir) {
  const Plane& plane = prepared.planes.at(plane_index);
  const auto start = std::chrono::steady_clock::now();
  // A plane left unstitched needs no stitching margin nor stitching's share of the memory.
  const bool boundary_confirmed =
      !config.stitch.enabled || BoundaryConfirmed(prepared, plane_index, config.stitch);
  ViewOptions view_options = prepared.view_options;
  if (!boundary_confirmed) view_options.stitching = false, view_options.margin_fraction = 0;
  PlaneCandidates candidates =
      FindCandidates(plane, *prepared.scene, prepared.excluded, *prepared.occluders,
                     prepared.scene_scale, photos, view_options, prepared.memory_gate);
  // The wait for the memory gate apart (`memory_wait`): that is the budget's cost, not the
  // plane's work.
  nlohmann::json seconds = {
      {"candidates",
       std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() -
           candidates.admission_wait_seconds},
      {"memory_wait", candidates.admission_wait_seconds}};
  PlaneResult result;
  // Admitted by the memory gate (FindCandidates isolates its work from there on): while this
  // plane waits for its own parallel work, its thread must not start another plane, which
  // could wait at the gate for this one.
  tbb::this_task_arena::isolate([&] {
    result = TextureFromCandidates(prepared, plane_index, candidates, config, boundary_confirmed,
                                   photos, debug_dir, &seconds);
  });
  result.report["seconds"] = std::move(seconds);
  return result;
}

}  // namespace twintex
