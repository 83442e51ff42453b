#include "twintex/stitch/stitch_plane.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "twintex/optimize/illumination.h"
#include "twintex/stitch/reference_registration.h"
#include "twintex/stitch/seams.h"

namespace twintex {
namespace fs = std::filesystem;

std::string StitchOptions::Check() const {
  if (!(margin_fraction >= 0 && margin_fraction <= 0.5))
    return "stitch.margin_fraction must be in [0, 0.5]";
  if (!(blend_strip >= 0)) return "blend.strip_width must be >= 0";
  if (!(max_icp_rms_fraction > 0) || !(max_rotation_deg > 0))
    return "stitch fallback limits must be positive";
  if (registration != "edges" && registration != "icp")
    return "stitch.registration must be edges or icp";
  if (!(registered_match_distance > 0)) return "lines.match_distance_registered must be positive";
  if (!(refined_max_shift >= 0)) return "registration.refined_max_shift must be >= 0";
  for (const std::string& p :
       {lines.Check(), icp.Check(), warp.Check(), edges.Check(), illumination.Check(),
        guard.Check()})
    if (!p.empty()) return p;
  return {};
}

namespace {

// Scaled pixel thresholds for one plane texture.
struct Thresholds {
  double merge_distance, merge_gap, min_length, match_distance, match_nonoverlap,
      cluster_min_length;
  double icp_distance, icp_merge, strip;
};

Thresholds Scale(const StitchOptions& o, const cv::Size& size) {
  const double s = o.lines.Scale(size);
  // Lengths and the merge tolerances follow the texture's size. The alignment tolerances
  // (D_l, ICP distances) do not: calibration error in texels does not shrink with the texture.
  auto px = [&](double v) { return std::max(1.5, v * s); };
  return {px(o.lines.merge_distance), px(o.lines.merge_gap),        px(o.lines.min_length),
          o.lines.match_distance,     px(o.lines.match_nonoverlap), px(o.lines.cluster_min_length),
          o.icp.max_distance,         o.icp.merge_point_distance,   px(o.blend_strip)};
}

LineSet Transformed(const LineSet& lines, const Rigid2& T) {
  LineSet out;
  for (const LineSegment& l : lines) out.push_back({T(l.a), T(l.b)});
  return out;
}

// ICP point clouds (§5.2, rigid alignment): the paper's end points (LoL0 end points merged
// within icp.merge_point_distance; B_i's corners). Beyond the paper, both clouds also get points
// every kIcpStep px along the LoL0 lines parallel to a boundary edge and along the edges, so that
// a boundary seen without its corners (cut by the photo's frame) still registers.
constexpr double kIcpStep = 5;

std::vector<Eigen::Vector2d> IcpTarget(const std::vector<Eigen::Vector2d>& corners,
                                       const std::vector<BoundaryEdge>& boundary) {
  std::vector<Eigen::Vector2d> out = corners;
  for (const BoundaryEdge& e : boundary) {
    const int n = static_cast<int>(e.segment.Length() / kIcpStep);
    for (int k = 1; k < n; ++k) out.push_back(e.segment.At(double(k) / n));
  }
  return out;
}

std::vector<Eigen::Vector2d> IcpSource(const LineSet& lol0,
                                       const std::vector<BoundaryEdge>& boundary,
                                       const Thresholds& th) {
  std::vector<Eigen::Vector2d> ends;
  for (const LineSegment& l : lol0) ends.push_back(l.a), ends.push_back(l.b);
  std::vector<Eigen::Vector2d> out = MergeClosePoints(ends, th.icp_merge);
  for (const LineSegment& l : lol0) {
    bool parallel = false;
    for (const BoundaryEdge& e : boundary)
      parallel = parallel ||
                 (AngleDeg(l, e.segment) <= 5 && EndPointDistance(l, e.segment) <= th.icp_distance);
    if (!parallel) continue;
    const int n = static_cast<int>(l.Length() / kIcpStep);
    for (int k = 1; k < n; ++k) out.push_back(l.At(double(k) / n));
  }
  return out;
}

// `positions` (CV_32FC2, continuous coordinates in the registered frame; below -1e5: none)
// taken back through T^-1 to OpenCV pixel indices of the projection, for cv::remap.
cv::Mat ToProjectionIndices(cv::Mat positions, const Rigid2& T) {
  const Rigid2 Ti = T.Inverse();
  for (int y = 0; y < positions.rows; ++y) {
    auto* row = positions.ptr<cv::Vec2f>(y);
    for (int x = 0; x < positions.cols; ++x) {
      if (row[x][0] < -1e5f) continue;
      const Eigen::Vector2d q = Ti(Eigen::Vector2d(row[x][0], row[x][1]));
      row[x] = cv::Vec2f(float(q.x() - 0.5), float(q.y() - 0.5));
    }
  }
  return positions;
}

cv::Point2f Cv(const Eigen::Vector2d& p) { return {float(p.x()), float(p.y())}; }

struct Stitched {
  cv::Mat image, mask;  // warped, in the plane raster
  LineSet lines;        // deformed LoL1
  std::vector<int> edge;
};

void DrawLines(cv::Mat* img, const LineSet& lines, const cv::Scalar& colour, int thickness) {
  for (const LineSegment& l : lines)
    cv::line(*img, Cv(l.a), Cv(l.b), colour, thickness, cv::LINE_AA);
}

void DrawMesh(cv::Mat* img, const AdaptiveMesh& mesh, bool deformed) {
  auto at = [&](int v) { return Cv(deformed ? mesh.Deformed(v) : mesh.vertices[v]); };
  for (const auto& t : mesh.triangles)
    for (int e = 0; e < 3; ++e)
      cv::line(*img, at(t[e]), at(t[(e + 1) % 3]), cv::Scalar(255, 255, 0), 1, cv::LINE_AA);
  for (const auto& chain : mesh.line_vertices)
    for (size_t k = 0; k + 1 < chain.size(); ++k)
      cv::line(*img, at(chain[k]), at(chain[k + 1]), cv::Scalar(255, 0, 255), 2, cv::LINE_AA);
}

}  // namespace

std::optional<PlaneTexture> StitchPlane(const Plane& plane, const PlaneCandidates& c,
                                        const Selection& s, const StitchOptions& o,
                                        nlohmann::json* report, const fs::path& debug_dir) {
  nlohmann::json& rep = *report;
  const cv::Size size = c.region.size();
  const int m = c.margin;
  const Thresholds th = Scale(o, cv::Size(size.width - 2 * m, size.height - 2 * m));
  const LineDetector detector = ParseLineDetector(o.lines.detector);
  // B_i in texel coordinates.
  std::vector<std::vector<Eigen::Vector2d>> loops;
  std::vector<Eigen::Vector2d> corners;
  for (const auto& loop : plane.loops) {
    loops.emplace_back();
    for (const Eigen::Vector2d& p : loop) {
      loops.back().push_back(c.raster.TexelOf(plane.ToWorld(p)));
      corners.push_back(loops.back().back());
    }
  }
  const std::vector<BoundaryEdge> boundary = BoundaryEdges(loops);
  LineSet boundary_lines;
  for (const BoundaryEdge& e : boundary) boundary_lines.push_back(e.segment);
  const std::vector<Eigen::Vector2d> icp_target = IcpTarget(corners, boundary);
  IcpOptions icp = o.icp;
  icp.max_distance = th.icp_distance;
  rep["stitch"] = {
      {"texel_px_scale", o.lines.Scale(cv::Size(size.width - 2 * m, size.height - 2 * m))},
      {"detector", o.lines.detector},
      {"margin_texels", m},
      // The stitching frame: texel (col, row) centre
      // = corner + (col+.5) texel u - (row+.5) texel v.
      {"raster",
       {{"corner", {c.raster.corner.x(), c.raster.corner.y(), c.raster.corner.z()}},
        {"u", {c.raster.u.x(), c.raster.u.y(), c.raster.u.z()}},
        {"v", {c.raster.v.x(), c.raster.v.y(), c.raster.v.z()}},
        {"texel", c.raster.texel}}}};
  auto fail = [&](const std::string& reason) -> std::optional<PlaneTexture> {
    rep["stitch"]["fallback"] = reason;
    spdlog::debug("plane {}: stitching falls back to the overlay: {}", plane.id, reason);
    return std::nullopt;
  };
  if (!debug_dir.empty()) fs::create_directories(debug_dir);

  std::vector<Stitched> done;
  cv::Mat observed(size, CV_8UC1, cv::Scalar(0));
  cv::Mat reference, reference_mask;  // grey of the refined photos stitched so far
  for (size_t n = 0; n < s.steps.size(); ++n) {
    const ProjectedImage& p = c.images[s.steps[n].candidate];
    nlohmann::json ir = {{"view", p.name}};
    cv::Mat gray;
    cv::cvtColor(p.image, gray, cv::COLOR_BGR2GRAY);
    // §5.1: segments inside the photo (not on the frame's edge), LoL0 for rigid alignment.
    const cv::Mat frame = p.frame.empty() ? p.mask : p.frame;
    cv::Mat inner;
    cv::erode(frame, inner, cv::Mat(), cv::Point(-1, -1), 3);
    auto inside = [&](const Eigen::Vector2d& q) {
      const int x = static_cast<int>(q.x()), y = static_cast<int>(q.y());
      return x >= 0 && y >= 0 && x < size.width && y < size.height && inner.at<uchar>(y, x);
    };
    LineSet segments;
    for (const LineSegment& l : DetectSegments(gray, detector, o.lines.elsed))
      if (inside(l.a) && inside(l.b)) segments.push_back(l);
    const LineSet lol0 =
        MergeLines(segments, o.lines.merge_cos, th.merge_distance, th.merge_gap, th.min_length);
    // Only the part of B_i this photo covers can register it.
    std::vector<Eigen::Vector2d> target;
    for (const Eigen::Vector2d& q : icp_target)
      if (inside(q)) target.push_back(q);
    const IcpResult align = AlignRigid(IcpSource(lol0, boundary, th), target, icp);
    ir["segments"] = segments.size();
    ir["lol0"] = lol0.size();
    ir["icp"] = {{"pairs", align.pairs},
                 {"rms_before_px", align.rms_before},
                 {"rms_after_px", align.rms_after},
                 {"rotation_deg", align.transform.AngleDeg()},
                 {"translation_px", {align.transform.t.x(), align.transform.t.y()}},
                 {"used", align.converged}};
    EdgeRegistration by_edges;
    // A photo whose pose was refined to the proxy's edges (refined_max_shift 0) is not moved;
    // another is registered to the refined ones stitched before it where it overlaps them.
    const bool trusted = p.pose_refined && o.refined_max_shift == 0;
    ReferenceRegistration by_reference;
    if (!trusted && o.registration == "edges" && !reference.empty()) {
      by_reference = RegisterToReference(gray, p.mask, reference, reference_mask,
                                         static_cast<int>(std::ceil(o.edges.max_shift)));
      ir["reference"] = {{"determined", by_reference.determined},
                         {"overlap_texels", by_reference.overlap},
                         {"score", by_reference.score},
                         {"translation_px", {by_reference.shift.x(), by_reference.shift.y()}}};
    }
    if (o.registration == "edges" && !trusted && !by_reference.determined) {
      // The first image is registered to B_i alone, so one edge may not move it far
      // (single_edge_max_shift); the later ones are also matched to the lines stitched before
      // them, and holding them at identity measured worse (bench/RESULTS.md).
      EdgeRegistrationOptions eo = o.edges;
      if (n > 0) eo.single_edge_max_shift = std::numeric_limits<double>::infinity();
      if (p.pose_refined) eo.max_shift = std::min(eo.max_shift, o.refined_max_shift);
      by_edges = RegisterToBoundaryEdges(gray, frame, p.mask, boundary, eo);
      ir["edges"] = {{"determined", by_edges.determined},
                     {"dof", by_edges.dof},
                     {"samples", by_edges.samples},
                     {"weak_edges_dropped", by_edges.weak_edges_dropped},
                     {"single_edge_held", by_edges.single_edge_held},
                     {"held_translation_px", {by_edges.held.t.x(), by_edges.held.t.y()}},
                     {"edge_contrast", by_edges.contrast},
                     {"score_identity", by_edges.score_identity},
                     {"score", by_edges.score},
                     {"rotation_deg", by_edges.transform.AngleDeg()},
                     {"translation_px", {by_edges.transform.t.x(), by_edges.transform.t.y()}}};
    }
    const bool fixed = trusted || by_reference.determined;  // not by B_i
    ir["registration"] = trusted                   ? "pose"
                         : by_reference.determined ? "reference"
                         : by_edges.determined     ? "edges"
                                                   : "icp";
    if (!fixed && !by_edges.determined) {
      if (align.converged && align.rms_after > o.max_icp_rms_fraction * th.icp_distance)
        return fail(fmt::format("{}: ICP residual {:.1f} px too high", p.name, align.rms_after));
      if (std::abs(align.transform.AngleDeg()) > o.max_rotation_deg)
        return fail(fmt::format("{}: ICP rotation {:.1f} deg too large", p.name,
                                align.transform.AngleDeg()));
    }
    const Rigid2 T = trusted ? Rigid2()
                     : by_reference.determined
                         ? Rigid2{Eigen::Matrix2d::Identity(), by_reference.shift}
                     : by_edges.determined ? by_edges.transform
                                           : align.transform;
    // LoL1: registered lines matched to B_i and refined (i-iv); LoL2 clusters.
    const LineSet lines = Transformed(MergeLines(segments, o.lines.merge_cos, th.merge_distance,
                                                 th.merge_gap, th.cluster_min_length),
                                      T);
    // D_l: the paper's 10 px allows for ICP's residual; after the edge registration a line more
    // than a few px from B_i or from a stitched line is another line (measured: #5 note).
    const double match_distance =
        fixed || by_edges.determined ? o.registered_match_distance : th.match_distance;
    const LoL1 lol1 = MatchBoundary(lines, boundary, o.lines.match_angle_deg, match_distance,
                                    th.match_nonoverlap);
    const auto lol2 = ClusterLines(lol1.lines, size, th.cluster_min_length,
                                   o.lines.max_center_distance, o.lines.max_radius);
    // Matches: boundary lines to their edges; the other lines to the lines of the images
    // already stitched (θ, D_l, and N < match_nonoverlap for boundary lines, overlap otherwise),
    // where those images saw the plane.
    std::vector<LineMatch> matches;
    size_t boundary_pairs = 0, reference_pairs = 0;
    for (size_t j = 0; j < lol1.lines.size(); ++j) {
      if (lol1.edge[j] >= 0) {
        matches.push_back({static_cast<int>(j), boundary[lol1.edge[j]].segment});
        ++boundary_pairs;
        continue;
      }
      const LineSegment& l = lol1.lines[j];
      const Eigen::Vector2d mid = l.Midpoint();
      const int mx = static_cast<int>(mid.x()), my = static_cast<int>(mid.y());
      if (mx < 0 || my < 0 || mx >= size.width || my >= size.height || !observed.at<uchar>(my, mx))
        continue;
      const LineSegment* best = nullptr;
      double best_d = match_distance;
      for (const Stitched& st : done)
        for (size_t k = 0; k < st.lines.size(); ++k) {
          const LineSegment& r = st.lines[k];
          if (AngleDeg(l, r) > o.lines.match_angle_deg) continue;
          const double d = EndPointDistance(l, r);
          const double nonoverlap = NonOverlap(l, r);
          if (d > best_d ||
              (st.edge[k] >= 0 ? nonoverlap > th.match_nonoverlap : !std::isfinite(nonoverlap)))
            continue;
          best_d = d, best = &r;
        }
      if (best) matches.push_back({static_cast<int>(j), *best}), ++reference_pairs;
    }
    // The adaptive mesh (CDT of LoL1) and its deformation (Eq. 5).
    AdaptiveMesh mesh = BuildAdaptiveMesh(lol1.lines, size);
    const WarpReport warp = SolveWarp(matches, o.warp, &mesh);
    ir["lol1"] = lol1.lines.size();
    ir["lol1_boundary"] = boundary_pairs;
    ir["lol1_refinement"] = {{"matched", lol1.matched_before_refinement},
                             {"dropped_tiny", lol1.dropped_tiny},
                             {"merged", lol1.merged},
                             {"extended", lol1.extended},
                             {"connected", lol1.connected}};
    ir["lol2_clusters"] = lol2.size();
    ir["matched_pairs"] = {{"boundary", boundary_pairs}, {"reference", reference_pairs}};
    ir["mesh"] = {{"vertices", mesh.vertices.size()}, {"triangles", mesh.triangles.size()}};
    ir["energy_before"] = warp.energy_before;
    ir["energy_after"] = warp.energy_after;
    ir["alignment_rms_px"] = {warp.alignment_rms_before, warp.alignment_rms_after};
    ir["cg_iterations"] = warp.cg_iterations;
    ir["foldovers_repaired"] = warp.foldovers_found - warp.foldovers_left;
    rep["stitch"]["images"].push_back(ir);
    if (warp.foldovers_left > 0)
      return fail(fmt::format("{}: {} fold-overs left after repair", p.name, warp.foldovers_left));
    if (warp.energy_after > warp.energy_before * (1 + 1e-9) + 1e-9)
      return fail(fmt::format("{}: warp energy not reduced", p.name));
    // Pixels: output -> mesh rest frame (registered) -> projection (T^-1), OpenCV index centres.
    const cv::Mat map = ToProjectionIndices(InverseWarpMap(mesh, size), T);
    double max_offset = 0;
    for (const Eigen::Vector2d& d : mesh.offsets) max_offset = std::max(max_offset, d.norm());
    const double max_shift = T.t.norm() + max_offset;
    // The visibility mask reaches a little beyond the polygon so that moved content fills it.
    cv::Mat source_mask;
    const int grow = static_cast<int>(std::ceil(max_shift)) + 1;
    cv::dilate(p.mask, source_mask,
               cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * grow + 1, 2 * grow + 1)));
    source_mask &= frame;
    if (!p.occluded.empty()) source_mask &= ~p.occluded;  // views/occluders: not where it is hidden
    Stitched st;
    cv::remap(p.image, st.image, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    cv::remap(source_mask, st.mask, map, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_CONSTANT);
    st.mask &= c.region;
    for (size_t j = 0; j < lol1.lines.size(); ++j) {
      const auto& chain = mesh.line_vertices[j];
      if (chain.size() < 2) continue;
      st.lines.push_back({mesh.Deformed(chain.front()), mesh.Deformed(chain.back())});
      st.edge.push_back(lol1.edge[j]);
    }
    if (!debug_dir.empty()) {
      cv::Mat lol = p.image.clone();
      DrawLines(&lol, segments, cv::Scalar(160, 160, 160), 1);
      // LoL0 as detected in this frame; LoL1 (below) is registered.
      DrawLines(&lol, lol0, cv::Scalar(0, 0, 255), 2);
      LineSet matched, others;
      for (size_t j = 0; j < lol1.lines.size(); ++j)
        (lol1.edge[j] >= 0 ? matched : others).push_back(lol1.lines[j]);
      DrawLines(&lol, Transformed(others, T.Inverse()), cv::Scalar(0, 200, 0), 1);
      DrawLines(&lol, Transformed(matched, T.Inverse()), cv::Scalar(200, 0, 200), 3);
      DrawLines(&lol, boundary_lines, cv::Scalar(0, 0, 128), 2);
      const std::string stem = fmt::format("plane_{:03d}_image_{}", plane.id, n + 1);
      cv::imwrite((debug_dir / (stem + "_lols.png")).string(), lol);
      cv::Mat centres(size, CV_32FC2), before, after = st.image.clone();
      for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x)
          centres.at<cv::Vec2f>(y, x) = cv::Vec2f(x + 0.5f, y + 0.5f);
      cv::remap(p.image, before, ToProjectionIndices(centres, T), cv::noArray(), cv::INTER_LINEAR);
      DrawMesh(&before, mesh, false);
      DrawMesh(&after, mesh, true);
      DrawLines(&before, boundary_lines, cv::Scalar(0, 0, 255), 1);
      DrawLines(&after, boundary_lines, cv::Scalar(0, 0, 255), 1);
      cv::imwrite((debug_dir / (stem + "_mesh_before.png")).string(), before);
      cv::imwrite((debug_dir / (stem + "_mesh_after.png")).string(), after);
    }
    observed |= st.mask;
    if (trusted) {
      if (reference.empty())
        reference = cv::Mat(size, CV_8UC1, cv::Scalar(0)),
        reference_mask = cv::Mat(size, CV_8UC1, cv::Scalar(0));
      cv::Mat g;
      cv::cvtColor(st.image, g, cv::COLOR_BGR2GRAY);
      const cv::Mat fresh = st.mask & ~reference_mask;
      g.copyTo(reference, fresh);
      reference_mask |= fresh;
    }
    done.push_back(std::move(st));
  }
  // §5.3 illumination adjustment before the seams are cut (the cut then sees consistent images);
  // `raw` keeps the images as warped for the report.
  std::vector<cv::Mat> raw, images, masks;
  for (const Stitched& st : done)
    raw.push_back(st.image), images.push_back(st.image.clone()), masks.push_back(st.mask);
  {
    IlluminationReport ill;
    AdjustIllumination(&images, masks, o.illumination, &ill);
    for (size_t n = 0; n < done.size(); ++n) done[n].image = images[n];
    rep["stitch"]["illumination"] = {
        {"enabled", o.illumination.enabled}, {"gain", ill.gain},   {"bias", ill.bias},
        {"histogram", ill.histogram},        {"local", ill.local}, {"pairs", ill.pairs}};
  }
  // Seams in selection order (the first selected is the base), then blending.
  cv::Mat labels(size, CV_32S, cv::Scalar(-1));
  cv::Mat composite(size, CV_8UC3, cv::Scalar::all(0)), cmask(size, CV_8UC1, cv::Scalar(0));
  double cut_total = 0;
  for (size_t n = 0; n < done.size(); ++n) {
    double cut = 0;
    const cv::Mat take = n == 0 ? done[0].mask
                                : GraphCutSeam(composite, cmask, done[n].image, done[n].mask,
                                               static_cast<int>(std::lround(th.strip)), &cut);
    cut_total += cut;
    labels.setTo(static_cast<int>(n), take);
    done[n].image.copyTo(composite, take);
    cmask |= take;
  }
  BlendReport blend;
  const cv::Mat blended =
      PoissonBlendSeams(images, masks, labels, static_cast<int>(std::lround(th.strip)), &blend);
  rep["stitch"]["seams"] = {{"cut_cost", cut_total}};
  rep["stitch"]["blend"] = {{"unknowns", blend.unknowns},
                            {"cg_iterations", blend.iterations},
                            {"seam_step_before", blend.seam_step_before},
                            {"seam_step_after", blend.seam_step_after}};
  // Brightness steps across the seams: the photos as warped, after the illumination adjustment,
  // and after blending.
  rep["stitch"]["illumination"]["seam_step"] = {{"unadjusted", SeamStep(raw, labels)},
                                                {"adjusted", blend.seam_step_before},
                                                {"blended", blend.seam_step_after}};
  const SeamBrightness unadjusted = SeamBrightnessStep(raw, masks, labels);
  const SeamBrightness adjusted = SeamBrightnessStep(images, masks, labels);
  rep["stitch"]["illumination"]["seam_brightness_step"] = {{"unadjusted", unadjusted.mean},
                                                           {"adjusted", adjusted.mean}};
  rep["stitch"]["illumination"]["seam_brightness_step_median"] = {{"unadjusted", unadjusted.median},
                                                                  {"adjusted", adjusted.median}};
  rep["stitch"]["fallback"] = nullptr;
  PlaneTexture t;
  t.plane = plane.id;
  t.raster = c.raster;
  t.region = c.region;
  t.image = blended;
  t.observed = cmask & c.region;
  t.source = cv::Mat(size, CV_16S, cv::Scalar(-1));
  for (size_t n = 0; n < done.size(); ++n)
    t.source.setTo(static_cast<int>(s.steps[n].candidate), (labels == static_cast<int>(n)) & c.region);
  return CropMargin(t, m);
}

}  // namespace twintex
