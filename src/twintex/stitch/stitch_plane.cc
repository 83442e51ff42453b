#include "twintex/stitch/stitch_plane.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "twintex/core/step_clock.h"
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
  if (!(registered_match_distance > 0)) return "lines.match_distance_registered must be positive";
  if (!(refined_max_shift >= 0)) return "registration.refined_max_shift must be >= 0";
  if (!(min_boundary_agreement >= 0 && min_boundary_agreement <= 1))
    return "stitch.min_boundary_agreement must be in [0, 1]";
  for (const std::string& p : {lines.Check(), icp.Check(), warp.Check(), edges.Check(),
                               illumination.Check(), guard.Check()})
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

// B_i in the plane raster's texels, and what registration and matching take from it.
struct StitchFrame {
  cv::Size size;
  int margin = 0;
  Thresholds th;
  std::vector<BoundaryEdge> boundary;
  LineSet boundary_lines;
  std::vector<Eigen::Vector2d> icp_target;
};

StitchFrame MakeStitchFrame(const Plane& plane, const PlaneCandidates& c, const StitchOptions& o) {
  StitchFrame f;
  f.size = c.region.size();
  f.margin = c.margin;
  f.th = Scale(o, cv::Size(f.size.width - 2 * f.margin, f.size.height - 2 * f.margin));
  std::vector<std::vector<Eigen::Vector2d>> loops;
  std::vector<Eigen::Vector2d> corners;
  for (const auto& loop : plane.loops) {
    loops.emplace_back();
    for (const Eigen::Vector2d& p : loop) {
      loops.back().push_back(c.raster.TexelOf(plane.ToWorld(p)));
      corners.push_back(loops.back().back());
    }
  }
  f.boundary = BoundaryEdges(loops);
  for (const BoundaryEdge& e : f.boundary) f.boundary_lines.push_back(e.segment);
  f.icp_target = IcpTarget(corners, f.boundary);
  return f;
}

// §5.1 in one projected image: its segments inside the photo (not on the frame's edge), LoL0.
struct ImageLines {
  cv::Mat gray, frame, inner;
  LineSet segments, lol0;
  bool Inside(const Eigen::Vector2d& q) const {
    const int x = static_cast<int>(q.x()), y = static_cast<int>(q.y());
    return x >= 0 && y >= 0 && x < inner.cols && y < inner.rows && inner.at<uchar>(y, x);
  }
};

ImageLines DetectImageLines(const ProjectedImage& p, const StitchFrame& f, const StitchOptions& o,
                            LineDetector detector) {
  ImageLines l;
  cv::cvtColor(p.image, l.gray, cv::COLOR_BGR2GRAY);
  l.frame = p.frame.empty() ? p.mask : p.frame;
  cv::erode(l.frame, l.inner, cv::Mat(), cv::Point(-1, -1), 3);
  for (const LineSegment& s : DetectSegments(l.gray, detector, o.lines.elsed))
    if (l.Inside(s.a) && l.Inside(s.b)) l.segments.push_back(s);
  l.lol0 = MergeLines(l.segments, o.lines.merge_cos, f.th.merge_distance, f.th.merge_gap,
                      f.th.min_length);
  return l;
}

// The rigid motion of one image onto B_i (§5.2, "rigid alignment"), by the first of: its pose
// was refined to the proxy's edges (not moved), the refined photos stitched before it, B_i's
// edges (stitch/edge_registration), ICP.
struct Registration {
  Rigid2 T;
  bool trusted = false;  // a refined pose, not moved
  bool fixed = false;    // not registered by B_i (trusted, or by the reference)
  bool by_edges = false;
  StitchFallback fallback = StitchFallback::kNone;
  std::string detail;
};

Registration RegisterImage(const ProjectedImage& p, size_t n, const ImageLines& lines,
                           const StitchFrame& f, const cv::Mat& reference,
                           const cv::Mat& reference_mask, const StitchOptions& o,
                           StitchImageReport* ir) {
  Registration reg;
  // Only the part of B_i this photo covers can register it.
  std::vector<Eigen::Vector2d> target;
  for (const Eigen::Vector2d& q : f.icp_target)
    if (lines.Inside(q)) target.push_back(q);
  IcpOptions icp = o.icp;
  icp.max_distance = f.th.icp_distance;
  ir->icp = AlignRigid(IcpSource(lines.lol0, f.boundary, f.th), target, icp);
  const IcpResult& align = ir->icp;
  // A photo whose pose was refined to the proxy's edges (refined_max_shift 0) is not moved;
  // another is registered to the refined ones stitched before it where it overlaps them.
  reg.trusted = p.pose_refined && o.refined_max_shift == 0;
  ReferenceRegistration by_reference;
  if (!reg.trusted && o.registration == StitchOptions::Registration::kEdges && !reference.empty()) {
    by_reference = RegisterToReference(lines.gray, p.mask, reference, reference_mask,
                                       static_cast<int>(std::ceil(o.edges.max_shift)));
    ir->reference = by_reference;
  }
  EdgeRegistration by_edges;
  if (o.registration == StitchOptions::Registration::kEdges && !reg.trusted &&
      !by_reference.determined) {
    // The first image is registered to B_i alone, so one edge may not move it far
    // (single_edge_max_shift); the later ones are also matched to the lines stitched before
    // them, and holding them at identity measured worse (bench/RESULTS.md).
    EdgeRegistrationOptions eo = o.edges;
    if (n > 0) eo.single_edge_max_shift = std::numeric_limits<double>::infinity();
    if (p.pose_refined) eo.max_shift = std::min(eo.max_shift, o.refined_max_shift);
    by_edges = RegisterToBoundaryEdges(lines.gray, lines.frame, p.mask, f.boundary, eo);
    ir->edges = by_edges;
  }
  reg.fixed = reg.trusted || by_reference.determined;
  reg.by_edges = by_edges.determined;
  ir->registration = reg.trusted               ? "pose"
                     : by_reference.determined ? "reference"
                     : by_edges.determined     ? "edges"
                                               : "icp";
  if (!reg.fixed && !by_edges.determined) {
    if (align.converged && align.rms_after > o.max_icp_rms_fraction * f.th.icp_distance) {
      reg.fallback = StitchFallback::kIcpResidual;
      reg.detail = fmt::format("{}: ICP residual {:.1f} px too high", p.name, align.rms_after);
      return reg;
    }
    if (std::abs(align.transform.AngleDeg()) > o.max_rotation_deg) {
      reg.fallback = StitchFallback::kIcpRotation;
      reg.detail =
          fmt::format("{}: ICP rotation {:.1f} deg too large", p.name, align.transform.AngleDeg());
      return reg;
    }
  }
  reg.T = reg.trusted               ? Rigid2()
          : by_reference.determined ? Rigid2{Eigen::Matrix2d::Identity(), by_reference.shift}
          : by_edges.determined     ? by_edges.transform
                                    : align.transform;
  return reg;
}

// The images stitched so far: each warped into the plane raster, with its deformed LoL1.
struct Stitched {
  cv::Mat image, mask;
  LineSet lines;
  std::vector<int> edge;
};

// LoL1 (registered lines matched to B_i and refined, i-iv), LoL2, and the line matches the
// warp aligns: boundary lines to their edges; the other lines to the lines of the images
// already stitched (θ, D_l, and N < match_nonoverlap for boundary lines, overlap otherwise),
// where those images saw the plane.
struct LineMatching {
  LoL1 lol1;
  std::vector<LineMatch> matches;
};

LineMatching MatchLines(const ImageLines& lines, const Registration& reg, const StitchFrame& f,
                        const std::vector<Stitched>& done, const cv::Mat& observed,
                        const StitchOptions& o, StitchImageReport* ir) {
  LineMatching m;
  const LineSet registered =
      Transformed(MergeLines(lines.segments, o.lines.merge_cos, f.th.merge_distance, f.th.merge_gap,
                             f.th.cluster_min_length),
                  reg.T);
  // D_l: the paper's 10 px allows for ICP's residual; after the edge registration a line more
  // than a few px from B_i or from a stitched line is another line (bench/RESULTS.md, stitching).
  const double match_distance =
      reg.fixed || reg.by_edges ? o.registered_match_distance : f.th.match_distance;
  m.lol1 = MatchBoundary(registered, f.boundary, o.lines.match_angle_deg, match_distance,
                         f.th.match_nonoverlap);
  const auto lol2 = ClusterLines(m.lol1.lines, f.size, f.th.cluster_min_length,
                                 o.lines.max_center_distance, o.lines.max_radius);
  for (size_t j = 0; j < m.lol1.lines.size(); ++j) {
    if (m.lol1.edge[j] >= 0) {
      m.matches.push_back({static_cast<int>(j), f.boundary[m.lol1.edge[j]].segment});
      ++ir->lol1_boundary;
      continue;
    }
    const LineSegment& l = m.lol1.lines[j];
    const Eigen::Vector2d mid = l.Midpoint();
    const int mx = static_cast<int>(mid.x()), my = static_cast<int>(mid.y());
    if (mx < 0 || my < 0 || mx >= f.size.width || my >= f.size.height ||
        !observed.at<uchar>(my, mx))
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
            (st.edge[k] >= 0 ? nonoverlap > f.th.match_nonoverlap : !std::isfinite(nonoverlap)))
          continue;
        best_d = d, best = &r;
      }
    if (best) m.matches.push_back({static_cast<int>(j), *best}), ++ir->reference_pairs;
  }
  ir->lol1 = m.lol1.lines.size();
  ir->matched_before_refinement = m.lol1.matched_before_refinement;
  ir->dropped_tiny = m.lol1.dropped_tiny;
  ir->merged = m.lol1.merged;
  ir->extended = m.lol1.extended;
  ir->connected = m.lol1.connected;
  ir->lol2_clusters = lol2.size();
  return m;
}

// The image through the deformed mesh and its rigid motion into the plane raster (Eq. 5).
Stitched WarpImage(const ProjectedImage& p, const ImageLines& lines, const AdaptiveMesh& mesh,
                   const LoL1& lol1, const Rigid2& T, const cv::Mat& region) {
  double max_offset = 0;
  for (const Eigen::Vector2d& d : mesh.offsets) max_offset = std::max(max_offset, d.norm());
  const double max_shift = T.t.norm() + max_offset;
  // The visibility mask reaches a little beyond the polygon so that moved content fills it.
  cv::Mat source_mask;
  const int grow = static_cast<int>(std::ceil(max_shift)) + 1;
  cv::dilate(p.mask, source_mask,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * grow + 1, 2 * grow + 1)));
  source_mask &= lines.frame;
  if (!p.occluded.empty()) source_mask &= ~p.occluded;  // views/occluders: not where it is hidden
  Stitched st;
  st.image.create(region.size(), p.image.type());
  st.mask.create(region.size(), CV_8UC1);
  // Pixels: output -> mesh rest frame (registered) -> projection (T^-1), OpenCV index centres;
  // the map band by band (8 bytes a texel: 43 MB for a 5.4 M-texel plane, if whole).
  constexpr int kBand = 256;
  tbb::parallel_for(0, (region.rows + kBand - 1) / kBand, [&](int band) {
    const cv::Range rows(band * kBand, std::min(region.rows, (band + 1) * kBand));
    const cv::Mat map = ToProjectionIndices(InverseWarpMap(mesh, region.size(), rows), T);
    cv::Mat image = st.image.rowRange(rows), mask = st.mask.rowRange(rows);
    cv::remap(p.image, image, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    cv::remap(source_mask, mask, map, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_CONSTANT);
  });
  st.mask &= region;
  for (size_t j = 0; j < lol1.lines.size(); ++j) {
    const auto& chain = mesh.line_vertices[j];
    if (chain.size() < 2) continue;
    st.lines.push_back({mesh.Deformed(chain.front()), mesh.Deformed(chain.back())});
    st.edge.push_back(lol1.edge[j]);
  }
  return st;
}

// Figs. 9-10: the LoLs over the projection, the adaptive mesh before and after the warp.
void WriteImageDebug(const fs::path& dir, int plane, size_t n, const ProjectedImage& p,
                     const ImageLines& lines, const LoL1& lol1, const Rigid2& T,
                     const AdaptiveMesh& mesh, const StitchFrame& f, const Stitched& st) {
  cv::Mat lol = p.image.clone();
  DrawLines(&lol, lines.segments, cv::Scalar(160, 160, 160), 1);
  // LoL0 as detected in this frame; LoL1 (below) is registered.
  DrawLines(&lol, lines.lol0, cv::Scalar(0, 0, 255), 2);
  LineSet matched, others;
  for (size_t j = 0; j < lol1.lines.size(); ++j)
    (lol1.edge[j] >= 0 ? matched : others).push_back(lol1.lines[j]);
  DrawLines(&lol, Transformed(others, T.Inverse()), cv::Scalar(0, 200, 0), 1);
  DrawLines(&lol, Transformed(matched, T.Inverse()), cv::Scalar(200, 0, 200), 3);
  DrawLines(&lol, f.boundary_lines, cv::Scalar(0, 0, 128), 2);
  const std::string stem = fmt::format("plane_{:03d}_image_{}", plane, n + 1);
  cv::imwrite((dir / (stem + "_lols.png")).string(), lol);
  cv::Mat centres(f.size, CV_32FC2), before, after = st.image.clone();
  for (int y = 0; y < f.size.height; ++y)
    for (int x = 0; x < f.size.width; ++x)
      centres.at<cv::Vec2f>(y, x) = cv::Vec2f(x + 0.5f, y + 0.5f);
  cv::remap(p.image, before, ToProjectionIndices(centres, T), cv::noArray(), cv::INTER_LINEAR);
  DrawMesh(&before, mesh, false);
  DrawMesh(&after, mesh, true);
  DrawLines(&before, f.boundary_lines, cv::Scalar(0, 0, 255), 1);
  DrawLines(&after, f.boundary_lines, cv::Scalar(0, 0, 255), 1);
  cv::imwrite((dir / (stem + "_mesh_before.png")).string(), before);
  cv::imwrite((dir / (stem + "_mesh_after.png")).string(), after);
}

// §5.3's illumination adjustment before the seams are cut (the cut then sees consistent
// images), graph-cut seams in selection order (the first selected is the base), Poisson
// blending.
PlaneTexture ComposeStitched(const Plane& plane, const PlaneCandidates& c, const Selection& s,
                             std::vector<Stitched>* done, const StitchFrame& f,
                             const StitchOptions& o, StitchReport* rep) {
  // `raw` keeps the images as warped for the report.
  std::vector<cv::Mat> raw, images, masks;
  for (const Stitched& st : *done)
    raw.push_back(st.image), images.push_back(st.image.clone()), masks.push_back(st.mask);
  StepClock clock([rep](const char* step, double t) { rep->seconds[step] += t; });
  AdjustIllumination(&images, masks, o.illumination, &rep->illumination);
  clock.Lap("illumination");
  for (size_t n = 0; n < done->size(); ++n) (*done)[n].image = images[n];
  cv::Mat labels(f.size, CV_32S, cv::Scalar(-1));
  cv::Mat composite(f.size, CV_8UC3, cv::Scalar::all(0)), cmask(f.size, CV_8UC1, cv::Scalar(0));
  const int strip = static_cast<int>(std::lround(f.th.strip));
  for (size_t n = 0; n < done->size(); ++n) {
    const Stitched& st = (*done)[n];
    double cut = 0;
    const cv::Mat take =
        n == 0 ? st.mask : GraphCutSeam(composite, cmask, st.image, st.mask, strip, &cut);
    rep->cut_cost += cut;
    labels.setTo(static_cast<int>(n), take);
    st.image.copyTo(composite, take);
    cmask |= take;
  }
  clock.Lap("seams");
  // Brightness steps across the seams: the photos as warped, after the illumination adjustment
  // (and, in the blend's report, after blending). The photos as warped are let go before the
  // blend, the largest step of a plane's memory.
  rep->composed = true;
  rep->illumination_enabled = o.illumination.enabled;
  rep->seam_step_unadjusted = SeamStep(raw, labels);
  rep->brightness_unadjusted = SeamBrightnessStep(raw, masks, labels);
  rep->brightness_adjusted = SeamBrightnessStep(images, masks, labels);
  raw.clear();
  const cv::Mat blended = PoissonBlendSeams(images, masks, labels, strip, &rep->blend);
  clock.Lap("blend");
  PlaneTexture t;
  t.plane = plane.id;
  t.raster = c.raster;
  t.region = c.region;
  t.image = blended;
  t.observed = cmask & c.region;
  t.source = cv::Mat(f.size, CV_16S, cv::Scalar(-1));
  for (size_t n = 0; n < done->size(); ++n)
    t.source.setTo(static_cast<int>(s.steps[n].candidate),
                   (labels == static_cast<int>(n)) & c.region);
  return CropMargin(t, f.margin);
}

nlohmann::json Vec(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }

}  // namespace

const char* ToString(StitchFallback f) {
  switch (f) {
    case StitchFallback::kNone:
      return "none";
    case StitchFallback::kIcpResidual:
      return "icp_residual";
    case StitchFallback::kIcpRotation:
      return "icp_rotation";
    case StitchFallback::kFoldovers:
      return "foldovers";
    case StitchFallback::kWarpEnergy:
      return "warp_energy";
    case StitchFallback::kWarpsRefused:
      return "warps_refused";
  }
  return "none";
}

nlohmann::json StitchImageReport::ToJson() const {
  nlohmann::json j = {
      {"view", view},
      {"segments", segments},
      {"lol0", lol0},
      {"icp",
       {{"pairs", icp.pairs},
        {"rms_before_px", icp.rms_before},
        {"rms_after_px", icp.rms_after},
        {"rotation_deg", icp.transform.AngleDeg()},
        {"translation_px", Vec(icp.transform.t)},
        {"used", icp.converged}}},
      {"registration", registration},
      {"lol1", lol1},
      {"lol1_boundary", lol1_boundary},
      {"lol1_refinement",
       {{"matched", matched_before_refinement},
        {"dropped_tiny", dropped_tiny},
        {"merged", merged},
        {"extended", extended},
        {"connected", connected}}},
      {"lol2_clusters", lol2_clusters},
      {"matched_pairs", {{"boundary", lol1_boundary}, {"reference", reference_pairs}}},
      {"mesh", {{"vertices", mesh_vertices}, {"triangles", mesh_triangles}}},
      {"energy_before", warp.energy_before},
      {"energy_after", warp.energy_after},
      {"alignment_rms_px", {warp.alignment_rms_before, warp.alignment_rms_after}},
      {"cg_iterations", warp.cg_iterations},
      {"foldovers_repaired", warp.foldovers_found - warp.foldovers_left}};
  if (reference)
    j["reference"] = {{"determined", reference->determined},
                      {"overlap_texels", reference->overlap},
                      {"score", reference->score},
                      {"translation_px", Vec(reference->shift)}};
  if (edges)
    j["edges"] = {{"determined", edges->determined},
                  {"dof", edges->dof},
                  {"samples", edges->samples},
                  {"weak_edges_dropped", edges->weak_edges_dropped},
                  {"single_edge_held", edges->single_edge_held},
                  {"held_translation_px", Vec(edges->held.t)},
                  {"edge_contrast", edges->contrast},
                  {"score_identity", edges->score_identity},
                  {"score", edges->score},
                  {"rotation_deg", edges->transform.AngleDeg()},
                  {"translation_px", Vec(edges->transform.t)}};
  return j;
}

nlohmann::json StitchReport::ToJson() const {
  nlohmann::json j = {{"texel_px_scale", texel_px_scale},
                      {"detector", detector},
                      {"margin_texels", margin},
                      // The stitching frame: texel (col, row) centre
                      // = corner + (col+.5) texel u - (row+.5) texel v.
                      {"raster",
                       {{"corner", {raster.corner.x(), raster.corner.y(), raster.corner.z()}},
                        {"u", {raster.u.x(), raster.u.y(), raster.u.z()}},
                        {"v", {raster.v.x(), raster.v.y(), raster.v.z()}},
                        {"texel", raster.texel}}}};
  for (const StitchImageReport& im : images) j["images"].push_back(im.ToJson());
  j["seconds"] = seconds;
  if (fallback != StitchFallback::kNone) {
    j["fallback"] = fallback_detail;
    j["fallback_kind"] = ToString(fallback);
    return j;
  }
  j["fallback"] = nullptr;
  if (!composed) return j;
  j["illumination"] = {
      {"enabled", illumination_enabled},
      {"gain", illumination.gain},
      {"bias", illumination.bias},
      {"histogram", illumination.histogram},
      {"local", illumination.local},
      {"pairs", illumination.pairs},
      {"seam_step",
       {{"unadjusted", seam_step_unadjusted},
        {"adjusted", blend.seam_step_before},
        {"blended", blend.seam_step_after}}},
      {"seam_brightness_step",
       {{"unadjusted", brightness_unadjusted.mean}, {"adjusted", brightness_adjusted.mean}}},
      {"seam_brightness_step_median",
       {{"unadjusted", brightness_unadjusted.median}, {"adjusted", brightness_adjusted.median}}}};
  j["seams"] = {{"cut_cost", cut_cost}};
  j["blend"] = {{"unknowns", blend.unknowns},
                {"cg_iterations", blend.iterations},
                {"seam_step_before", blend.seam_step_before},
                {"seam_step_after", blend.seam_step_after}};
  return j;
}

std::optional<PlaneTexture> StitchPlane(const Plane& plane, const PlaneCandidates& c,
                                        const Selection& s, const StitchOptions& o,
                                        StitchReport* report, const fs::path& debug_dir,
                                        const WarpedViewsCheck& check) {
  StitchReport& rep = *report;
  rep = StitchReport();
  const StitchFrame f = MakeStitchFrame(plane, c, o);
  const LineDetector detector = o.lines.detector;
  rep.texel_px_scale =
      o.lines.Scale(cv::Size(f.size.width - 2 * f.margin, f.size.height - 2 * f.margin));
  rep.detector = ToString(o.lines.detector);
  rep.margin = f.margin;
  rep.raster = c.raster;
  auto fail = [&](StitchFallback why, const std::string& detail) -> std::optional<PlaneTexture> {
    rep.fallback = why;
    rep.fallback_detail = detail;
    spdlog::debug("plane {}: stitching falls back to the overlay: {}", plane.id, detail);
    return std::nullopt;
  };
  if (!debug_dir.empty()) fs::create_directories(debug_dir);

  std::vector<Stitched> done;
  cv::Mat observed(f.size, CV_8UC1, cv::Scalar(0));
  cv::Mat reference, reference_mask;  // grey of the refined photos stitched so far
  for (size_t n = 0; n < s.steps.size(); ++n) {
    const ProjectedImage& p = c.images[s.steps[n].candidate];
    StitchImageReport ir;
    ir.view = p.name;
    StepClock clock([&rep](const char* step, double t) { rep.seconds[step] += t; });
    const ImageLines lines = DetectImageLines(p, f, o, detector);
    ir.segments = lines.segments.size();
    ir.lol0 = lines.lol0.size();
    clock.Lap("lines");
    const Registration reg = RegisterImage(p, n, lines, f, reference, reference_mask, o, &ir);
    clock.Lap("registration");
    if (reg.fallback != StitchFallback::kNone) return fail(reg.fallback, reg.detail);
    const LineMatching lm = MatchLines(lines, reg, f, done, observed, o, &ir);
    clock.Lap("matching");
    // The adaptive mesh (CDT of LoL1) and its deformation (Eq. 5).
    AdaptiveMesh mesh = BuildAdaptiveMesh(lm.lol1.lines, f.size);
    ir.warp = SolveWarp(lm.matches, o.warp, &mesh);
    clock.Lap("warp");
    ir.mesh_vertices = mesh.vertices.size();
    ir.mesh_triangles = mesh.triangles.size();
    rep.images.push_back(ir);
    if (ir.warp.foldovers_left > 0)
      return fail(StitchFallback::kFoldovers, fmt::format("{}: {} fold-overs left after repair",
                                                          p.name, ir.warp.foldovers_left));
    if (ir.warp.energy_after > ir.warp.energy_before * (1 + 1e-9) + 1e-9)
      return fail(StitchFallback::kWarpEnergy, fmt::format("{}: warp energy not reduced", p.name));
    Stitched st = WarpImage(p, lines, mesh, lm.lol1, reg.T, c.region);
    clock.Lap("resampling");
    if (!debug_dir.empty())
      WriteImageDebug(debug_dir, plane.id, n, p, lines, lm.lol1, reg.T, mesh, f, st);
    observed |= st.mask;
    if (reg.trusted) {
      if (reference.empty())
        reference = cv::Mat(f.size, CV_8UC1, cv::Scalar(0)),
        reference_mask = cv::Mat(f.size, CV_8UC1, cv::Scalar(0));
      cv::Mat g;
      cv::cvtColor(st.image, g, cv::COLOR_BGR2GRAY);
      const cv::Mat fresh = st.mask & ~reference_mask;
      g.copyTo(reference, fresh);
      reference_mask |= fresh;
    }
    done.push_back(std::move(st));
  }
  if (check) {
    std::vector<cv::Mat> images, masks;
    for (const Stitched& st : done) images.push_back(st.image), masks.push_back(st.mask);
    if (const std::optional<std::string> why = check(images, masks))
      return fail(StitchFallback::kWarpsRefused, *why);
  }
  return ComposeStitched(plane, c, s, &done, f, o, &rep);
}

}  // namespace twintex
