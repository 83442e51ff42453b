#include "twintex/views/projected_image.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <optional>

namespace twintex {

std::string ViewOptions::Check() const {
  if (!(max_view_angle_deg > 0 && max_view_angle_deg <= 90))
    return "views.max_view_angle_deg must be in (0, 90]";
  if (!(max_texel_angle_deg > 0 && max_texel_angle_deg <= 90))
    return "views.max_texel_angle_deg must be in (0, 90]";
  if (!(max_grazing_angle_deg >= max_texel_angle_deg && max_grazing_angle_deg < 90))
    return "views.max_grazing_angle_deg must be in [views.max_texel_angle_deg, 90)";
  if (!(max_distance_factor > 0) || !(max_texel_distance_factor > 0))
    return "distance factors must be positive";
  if (!(min_visible_fraction >= 0 && min_visible_fraction < 1))
    return "views.min_visible_fraction must be in [0, 1)";
  if (!(texel_size >= 0)) return "views.texel_size must be >= 0";
  if (max_texture_size < 16 || max_texture_size > 32768)
    return "views.max_texture_size must be 16..32768";
  if (visibility_cell < 1 || visibility_cell > 64) return "views.visibility_cell must be 1..64";
  if (visibility_min_cells < 0) return "views.visibility_min_cells must be >= 0";
  if (max_plane_memory_mb < 64) return "views.max_plane_memory_mb must be at least 64";
  if (!(margin_fraction >= 0 && margin_fraction <= 0.5))
    return "stitch.margin_fraction must be in [0, 0.5]";
  return {};
}

namespace {

struct ViewGeometry {
  size_t index;
  double distance, cos_angle, gsd;
  double focal;
  Eigen::Vector3d looked_at;  // where on the plane the view looks (distance, angle, GSD there)
  double seen = 0;            // fraction of the plane samples in its frame
};

// The photo's pixels that warping `rect` through M (rect texel -> photo pixel) can read: the
// bounding box of the rect's corners' images, grown by the bilinear footprint, within the photo;
// the whole photo where a corner lies behind the camera (the image is then not their hull).
cv::Rect SampledPart(const cv::Matx33d& M, cv::Size rect, cv::Size photo) {
  const cv::Rect whole(cv::Point(0, 0), photo);
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const double x : {-0.5, rect.width - 0.5})
    for (const double y : {-0.5, rect.height - 0.5}) {
      const cv::Vec3d q = M * cv::Vec3d(x, y, 1);
      if (!(q[2] > 1e-12)) return whole;
      x0 = std::min(x0, q[0] / q[2]), x1 = std::max(x1, q[0] / q[2]);
      y0 = std::min(y0, q[1] / q[2]), y1 = std::max(y1, q[1] / q[2]);
    }
  constexpr double kFootprint = 2;
  const auto clamp = [](double v) { return std::clamp(v, -1e9, 1e9); };
  const cv::Point tl(int(std::floor(clamp(x0 - kFootprint))),
                     int(std::floor(clamp(y0 - kFootprint))));
  const cv::Point br(int(std::ceil(clamp(x1 + kFootprint))) + 1,
                     int(std::ceil(clamp(y1 + kFootprint))) + 1);
  const cv::Rect part = cv::Rect(tl, br) & whole;
  return part.empty() ? whole : part;
}

// An all-255 8-bit image of `size`: a view of one shared image grown to the largest size asked
// for (every candidate of an unmasked photo warps one; making it afresh each time was a photo-
// sized allocation, fill and page faults per candidate). Read-only: warps read only the view's
// own pixels.
cv::Mat White(cv::Size size) {
  static std::mutex mutex;
  static cv::Mat white;
  std::lock_guard<std::mutex> lock(mutex);
  if (white.cols < size.width || white.rows < size.height)
    white = cv::Mat(std::max(white.rows, size.height), std::max(white.cols, size.width), CV_8UC1,
                    cv::Scalar(255));
  return white(cv::Rect(cv::Point(0, 0), size));
}

// Samples the photo over `rect` of the raster as `p` asks (its blur and homography) into
// `image`, and into `inside` the texels whose bilinear sample lies wholly inside the photo and
// its mask: warping the usable pixels (a white frame without a mask) the same way (same
// fixed-point weights) keeps 255 exactly there and less where the black outside is mixed in. The
// visibility grid is tested at cell centres, so without this a cell straddling the frame's edge
// brings dark texels into the mask (and into seams). Eroding a nearest-neighbour frame by a texel
// instead dropped a band along every frame edge, wide on coarse rasters: with 0.86 m texels on a
// ground seen from the ground, 13 % of the ground points the photos see.
void Warp(const PhotoCache::Photo& photo, const ProjectedImage& p, const cv::Rect& rect,
          cv::Mat* image, cv::Mat* inside) {
  // The rect's texel (x, y) is the raster's (x + rect.x, y + rect.y).
  cv::Matx33d M = p.texel_to_pixel * cv::Matx33d(1, 0, rect.x, 0, 1, rect.y, 0, 0, 1);
  // Into a new buffer: the cached photo is shared with the other planes' threads (blurring it
  // in place made every plane's result depend on which planes ran before it). Only the part of
  // the photo the rect samples is blurred, with the kernel's reach around it, copied out first
  // so that the filter sees a whole image (the same pixels as blurring the whole photo): a plane
  // seen small or at a grazing angle samples a corner of it (castle-P19's ground: blurring whole
  // photos was a third of its candidates' time). OpenCV 4.6 blurs a part left in place (its
  // border read from the photo around it) differently, by up to a grey level.
  cv::Mat source = photo.image, usable = photo.usable;
  if (p.blur_sigma > 0) {
    const cv::Rect part = SampledPart(M, rect.size(), photo.image.size());
    const int pad = static_cast<int>(std::ceil(4 * p.blur_sigma)) + 2;
    const cv::Rect padded =
        cv::Rect(part.x - pad, part.y - pad, part.width + 2 * pad, part.height + 2 * pad) &
        cv::Rect(0, 0, photo.image.cols, photo.image.rows);
    M = cv::Matx33d(1, 0, -padded.x, 0, 1, -padded.y, 0, 0, 1) * M;
    const bool whole = padded.size() == photo.image.size();  // no copy needed then
    cv::Mat blurred;
    cv::GaussianBlur(whole ? photo.image : photo.image(padded).clone(), blurred, cv::Size(),
                     p.blur_sigma);
    source = blurred;
    // A texel whose sample touches a masked pixel is outside (below); after the blur, one
    // within its kernel (3 sigma) of one.
    if (!usable.empty()) {
      const int r = static_cast<int>(std::ceil(3 * p.blur_sigma));
      cv::Mat eroded;
      cv::erode(whole ? photo.usable : photo.usable(padded).clone(), eroded,
                cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * r + 1, 2 * r + 1)));
      usable = eroded;
    }
  }
  cv::warpPerspective(source, *image, M, rect.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT);
  // A texel whose sample touches a masked pixel is outside (never texture, lines, registration
  // or colour statistics).
  if (usable.empty()) usable = White(source.size());
  cv::Mat warped;
  cv::warpPerspective(usable, warped, M, rect.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT);
  *inside = warped == 255;
}

// The views not in `excluded` that pass the view-level filters of §4 for `plane`: in front of
// it, viewing angle, distance, and the plane in the frustum, tested at the centre, the corners
// and a 16 x 16 grid of points inside the polygon.
std::vector<ViewGeometry> FilterViews(const Plane& plane, const Scene& scene,
                                      const std::vector<bool>& excluded, double scene_scale,
                                      const ViewOptions& o) {
  const Eigen::Vector3d centre = plane.ToWorld(0.5 * (plane.min + plane.max));
  const double cos_view = std::cos(o.max_view_angle_deg * M_PI / 180);
  const double cos_grazing = std::cos(o.max_grazing_angle_deg * M_PI / 180);
  // View-level filters: in front of the plane, viewing angle, distance, plane in the frustum,
  // tested at the centre, the corners and a 16 x 16 grid of points inside the polygon.
  std::vector<Eigen::Vector3d> plane_samples = {centre};
  for (const auto& loop : plane.loops)
    for (const auto& p : loop) plane_samples.push_back(plane.ToWorld(p));
  for (int gy = 0; gy < 16; ++gy)
    for (int gx = 0; gx < 16; ++gx) {
      const Eigen::Vector2d ab(plane.min.x() + (gx + 0.5) / 16 * (plane.max.x() - plane.min.x()),
                               plane.min.y() + (gy + 0.5) / 16 * (plane.max.y() - plane.min.y()));
      if (plane.Contains(ab)) plane_samples.push_back(plane.ToWorld(ab));
    }
  std::vector<ViewGeometry> views;
  for (size_t i = 0; i < scene.views.size(); ++i) {
    if (i < excluded.size() && excluded[i]) continue;
    const View& v = scene.views[i];
    const Camera cam = scene.CameraOf(v).UndistortedPinhole();
    const Eigen::Vector3d C = v.Center();
    if (plane.normal.dot(C) - plane.offset <= 0) continue;  // behind the plane
    // A large plane (the ground) passes if some part of it is seen well enough; the per-texel
    // filters below do the rest.
    const std::vector<Eigen::Vector3d>& samples = plane_samples;
    bool passes = false, any_in_frustum = false;
    // Where the view sees the plane: the mean of the samples in its frame (the plane centre of
    // a large ground can lie under a building, far from every photo's footprint).
    Eigen::Vector3d seen_sum = Eigen::Vector3d::Zero();
    int seen_count = 0;
    for (const Eigen::Vector3d& X : samples) {
      const Eigen::Vector3d ray = X - C;
      const double d = ray.norm();
      if (-ray.dot(plane.normal) / d >= cos_view && d <= o.max_distance_factor * scene_scale)
        passes = true;
      const auto px = v.Project(cam, X);
      if (px && px->x() >= 0 && px->y() >= 0 && px->x() < cam.width && px->y() < cam.height) {
        any_in_frustum = true;
        if (-ray.dot(plane.normal) / d >= cos_grazing) seen_sum += X, ++seen_count;
      }
    }
    Eigen::Vector3d looked_at = seen_count > 0 ? Eigen::Vector3d(seen_sum / seen_count) : centre;
    // A plane can also fill the frustum with all samples outside: test the image centre ray.
    if (!any_in_frustum) {
      const Eigen::Vector3d axis = v.R.row(2).transpose();
      const double denom = axis.dot(plane.normal);
      if (denom < 0) {
        const double t = (plane.offset - plane.normal.dot(C)) / denom;
        any_in_frustum = t > 0 && plane.Contains(plane.ToPlane(C + t * axis));
        if (any_in_frustum) looked_at = C + t * axis;
      }
    }
    if (!passes || !any_in_frustum) continue;
    const Eigen::Vector3d to_plane = looked_at - C;
    const double dist = to_plane.norm();
    const double cos_angle = std::max(0.0, -to_plane.dot(plane.normal) / dist);
    // A pixel's footprint is d/f across the viewing direction and d/(f cos) along it; the GSD is
    // the longer. (A texel of the footprint's area, d/(f sqrt(cos)), gave the ground 3x the
    // texels on herz-jesu-P8, 3x the texture time, and held-out SSIM 0.004 lower: the finer
    // ground detail sits off by the proxy's height error.)
    views.push_back({i, dist, cos_angle, dist / (cam.FocalX() * std::max(cos_angle, 0.1)),
                     cam.FocalX(), looked_at, double(seen_count) / double(samples.size())});
  }
  return views;
}

}  // namespace

cv::Mat PlacedOn(const cv::Mat& part, cv::Point part_offset, const cv::Rect& rect) {
  cv::Mat out(rect.size(), part.type(), cv::Scalar::all(0));
  const cv::Rect common = cv::Rect(part_offset, part.size()) & rect;
  if (common.area() > 0) part(common - part_offset).copyTo(out(common - rect.tl()));
  return out;
}

size_t ProjectedImage::Bytes() const {
  size_t bytes = 0;
  for (const cv::Mat* m : {&image, &mask, &frame, &occluded, &grazing, &resolution, &cos_angle})
    bytes += m->total() * m->elemSize();
  return bytes;
}

void ProjectOverRaster(ProjectedImage* p, const PlaneCandidates& c, PhotoCache* photos) {
  const cv::Rect whole(0, 0, c.raster.width, c.raster.height);
  const auto photo = photos->Get(p->view_index, p->reduction);
  cv::Mat image;
  Warp(*photo, *p, whole, &image, &p->frame);
  p->mask = PlacedOn(p->mask, p->offset, whole);
  if (!p->grazing.empty()) p->grazing = PlacedOn(p->grazing, p->offset, whole);
  if (!p->occluded.empty()) p->occluded = PlacedOn(p->occluded, p->offset, whole);
  p->image = image;
  p->offset = {0, 0};
}

PlaneRaster MakePlaneRaster(const Plane& plane, double texel, int margin) {
  PlaneRaster r;
  r.u = plane.u;
  r.v = plane.v;
  r.normal = plane.normal;
  r.texel = texel;
  r.width = std::max(1, static_cast<int>(std::ceil((plane.max.x() - plane.min.x()) / texel))) +
            2 * margin;
  r.height = std::max(1, static_cast<int>(std::ceil((plane.max.y() - plane.min.y()) / texel))) +
             2 * margin;
  r.corner = plane.ToWorld({plane.min.x() - margin * texel, plane.max.y() + margin * texel});
  return r;
}

cv::Mat PlaneRegion(const Plane& plane, const PlaneRaster& R) {
  cv::Mat region(R.height, R.width, CV_8UC1, cv::Scalar(0));
  if (plane.loops.empty() || R.width <= 0 || R.height <= 0) return region;
  // The even-odd test of Plane::Contains, with each row testing only the boundary edges whose
  // y-range meets the row's: a polygon of n corners costs O(n + texels) instead of O(n texels),
  // and every edge that can count is evaluated with the same expression (same bits).
  std::vector<double> row_lo(R.height), row_hi(R.height);
  double slack = 0;
  for (const auto& loop : plane.loops)
    for (const auto& p : loop) slack = std::max(slack, std::abs(p.y()));
  slack = 1e-9 * (slack + R.texel * (R.width + R.height));
  for (int r = 0; r < R.height; ++r) {
    const double a = plane.ToPlane(R.TexelCenter(0, r)).y();
    const double b = plane.ToPlane(R.TexelCenter(R.width - 1, r)).y();
    row_lo[r] = std::min(a, b) - slack;
    row_hi[r] = std::max(a, b) + slack;
  }
  struct Edge {
    const Eigen::Vector2d *i, *j;
  };
  std::vector<std::vector<std::vector<Edge>>> rows(plane.loops.size(),
                                                   std::vector<std::vector<Edge>>(R.height));
  for (size_t l = 0; l < plane.loops.size(); ++l) {
    const auto& poly = plane.loops[l];
    for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
      const double lo = std::min(poly[i].y(), poly[j].y()), hi = std::max(poly[i].y(), poly[j].y());
      if (!(lo < hi)) continue;  // a horizontal edge never changes the parity
      // Rows run from high y (row 0) to low y: those whose range meets [lo, hi].
      const int first = static_cast<int>(
          std::partition_point(row_lo.begin(), row_lo.end(), [&](double y) { return y > hi; }) -
          row_lo.begin());
      for (int r = first; r < R.height && row_hi[r] >= lo; ++r)
        rows[l][r].push_back({&poly[i], &poly[j]});
    }
  }
  tbb::parallel_for(0, R.height, [&](int r) {
    for (int c = 0; c < R.width; ++c) {
      const Eigen::Vector2d q = plane.ToPlane(R.TexelCenter(c, r));
      bool in = false;
      for (size_t l = 0; l < plane.loops.size(); ++l) {
        bool inside = false;
        for (const Edge& e : rows[l][r])
          if ((e.i->y() > q.y()) != (e.j->y() > q.y()) &&
              q.x() < (e.j->x() - e.i->x()) * (q.y() - e.i->y()) / (e.j->y() - e.i->y()) + e.i->x())
            inside = !inside;
        if (l == 0)
          in = inside;
        else if (inside)
          in = false;
        if (!in) break;
      }
      if (in) region.at<uchar>(r, c) = 255;
    }
  });
  return region;
}

std::vector<size_t> CandidateViews(const Plane& plane, const Scene& scene,
                                   const std::vector<bool>& excluded, double scene_scale,
                                   const ViewOptions& options) {
  std::vector<size_t> out;
  for (const ViewGeometry& g : FilterViews(plane, scene, excluded, scene_scale, options))
    out.push_back(g.index);
  return out;
}

PlaneCandidates FindCandidates(const Plane& plane, const Scene& scene,
                               const std::vector<bool>& excluded, const RayCaster& occluders,
                               double scene_scale, PhotoCache* photos, const ViewOptions& o,
                               MemoryGate* gate) {
  PlaneCandidates out;
  const double cos_texel = std::cos(o.max_texel_angle_deg * M_PI / 180);
  const double cos_grazing = std::cos(o.max_grazing_angle_deg * M_PI / 180);
  const std::vector<ViewGeometry> views = FilterViews(plane, scene, excluded, scene_scale, o);
  spdlog::debug("plane {}: {} views pass the view-level filters", plane.id, views.size());
  // Texel size: given, or the GSD at which the candidates at least that fine cover the plane
  // twice (by their share of the plane samples in frame), at most the candidates' median GSD;
  // capped so that the texture fits max_texture_size. The median alone follows the many far
  // photos of a drone capture: on the synthetic building (proxy 0.15 m off) it left the walls
  // 2-3x coarser than the ground-level photos that texture them, held-out SSIM 0.58 against
  // 0.66 (bench/RESULTS.md).
  double texel = o.texel_size;
  if (texel <= 0) {
    std::vector<double> gsd;
    for (const auto& g : views) gsd.push_back(g.gsd);
    if (gsd.empty()) gsd.push_back(scene_scale / 1024);
    std::nth_element(gsd.begin(), gsd.begin() + gsd.size() / 2, gsd.end());
    texel = gsd[gsd.size() / 2];
    std::vector<const ViewGeometry*> finest;
    for (const auto& g : views) finest.push_back(&g);
    std::sort(finest.begin(), finest.end(),
              [](const ViewGeometry* a, const ViewGeometry* b) { return a->gsd < b->gsd; });
    double covered = 0;
    for (const ViewGeometry* g : finest)
      if ((covered += g->seen) >= 2) {
        texel = std::min(texel, g->gsd);
        break;
      }
  }
  const double extent = std::max(plane.max.x() - plane.min.x(), plane.max.y() - plane.min.y());
  if (texel < extent / o.max_texture_size)
    texel = extent / o.max_texture_size, out.texel_limit = "max_texture_size";
  // Per-texel visibility on a grid of cells (sized on the raster without margin), then
  // projection. The margin (stitching) is a whole number of cells, so that the cells fall on
  // the same texels with it as without: a view that sees a plane barely is then a candidate
  // in both (it was not, and stitching lost to its own overlay on a proxy 0.15 m off).
  // Bounded memory: the plane's estimated working set (each candidate over the bounding box of
  // what it sees, and the whole raster's own buffers) stays under max_plane_memory_mb, and
  // under what `gate` can admit; a finer texel is coarsened to fit.
  const double diagonal = (plane.max - plane.min).norm();
  const double max_bytes =
      std::min(double(o.max_plane_memory_mb) * (1 << 20),
               gate ? double(gate->largest_item()) : std::numeric_limits<double>::infinity());
  struct Visibility {
    cv::Mat grid, wide_grid, resolution, cos_angle;
    cv::Rect cells;  // bounding box of the cells seen (wide_grid)
  };
  std::vector<Visibility> seen(views.size());
  int cell = 1, gw = 1, gh = 1;
  bool stitch = o.stitching;
  auto lay_raster = [&] {
    const PlaneRaster bare = MakePlaneRaster(plane, texel);
    cell = std::clamp(static_cast<int>(std::sqrt(double(bare.width) * bare.height /
                                                 std::max(1, o.visibility_min_cells))),
                      1, o.visibility_cell);
    out.margin = stitch ? cell * static_cast<int>(
                                     std::ceil(o.margin_fraction * diagonal / texel / double(cell)))
                        : 0;
    out.raster = MakePlaneRaster(plane, texel, out.margin);
    gw = (out.raster.width + cell - 1) / cell, gh = (out.raster.height + cell - 1) / cell;
    // The raster's own buffers and every view's visibility grids, before any projection.
    const double per_texel = PlaneCandidates::kRasterBytesPerTexel +
                             (stitch ? PlaneCandidates::kStitchBytesPerTexel : 0);
    return double(out.raster.width) * out.raster.height * per_texel +
           double(views.size()) * gw * gh * PlaneCandidates::kGridBytesPerCell;
  };
  // Over the limit: first stitching goes (the plane keeps its texel and gets the overlay, as
  // with stitching off), then the texel is coarsened.
  auto shrink = [&](double bytes) {
    if (stitch) {
      stitch = false;
      out.stitch_skipped = true;
      return;
    }
    texel *= std::max(1.01, std::sqrt(bytes / max_bytes));
    out.texel_limit = "memory";
  };
  // First what is known without ray casting, then with each view's footprint.
  for (int i = 0; i < 64; ++i) {
    const double fixed = lay_raster();
    if (fixed <= max_bytes) break;
    shrink(fixed);
  }
  for (int attempt = 0;; ++attempt) {
    const double fixed = lay_raster();
    const PlaneRaster& R = out.raster;
    tbb::parallel_for(size_t(0), views.size(), [&](size_t k) {
      const View& v = scene.views[views[k].index];
      const Camera cam = scene.CameraOf(v).UndistortedPinhole();
      const Eigen::Vector3d C = v.Center();
      Visibility& vis = seen[k];
      vis.grid = cv::Mat(gh, gw, CV_8UC1, cv::Scalar(0));
      vis.wide_grid = cv::Mat(gh, gw, CV_8UC1, cv::Scalar(0));
      vis.resolution = cv::Mat(gh, gw, CV_32F, cv::Scalar(0));
      vis.cos_angle = cv::Mat(gh, gw, CV_32F, cv::Scalar(0));
      // Row by row: the cells the view could see, then one batch of occlusion rays for them
      // (coherent rays from the camera centre).
      struct Cell {
        int gx;
        double dist, cos_ray;
      };
      std::vector<Cell> cells;
      std::vector<Eigen::Vector3f> directions;
      std::vector<float> reach;
      std::vector<uint8_t> occluded;
      for (int gy = 0; gy < gh; ++gy) {
        cells.clear(), directions.clear(), reach.clear();
        for (int gx = 0; gx < gw; ++gx) {
          const int c = std::min(gx * cell + cell / 2, R.width - 1),
                    r = std::min(gy * cell + cell / 2, R.height - 1);
          const Eigen::Vector3d X = R.TexelCenter(c, r);
          const auto px = v.Project(cam, X);
          if (!px || px->x() < 0 || px->y() < 0 || px->x() >= cam.width || px->y() >= cam.height)
            continue;
          const Eigen::Vector3d ray = X - C;
          const double dist = ray.norm();
          const double cos_ray = -ray.dot(R.normal) / dist;
          if (cos_ray < cos_grazing || dist > o.max_texel_distance_factor * scene_scale) continue;
          // Occluded when anything is hit before the texel (the plane itself is not reached).
          const double tol = std::max(1e-3 * dist, 1e-4 * scene_scale);
          cells.push_back({gx, dist, cos_ray});
          directions.push_back((ray / dist).cast<float>());
          reach.push_back(static_cast<float>(dist - tol));
        }
        occluders.Occluded(C.cast<float>(), directions, 0, reach, &occluded);
        for (size_t i = 0; i < cells.size(); ++i) {
          if (occluded[i]) continue;
          const auto [gx, dist, cos_ray] = cells[i];
          vis.wide_grid.at<uchar>(gy, gx) = 255;
          if (cos_ray >= cos_texel) vis.grid.at<uchar>(gy, gx) = 255;
          vis.resolution.at<float>(gy, gx) =
              static_cast<float>(views[k].focal * std::sqrt(cos_ray) / dist);
          vis.cos_angle.at<float>(gy, gx) = static_cast<float>(cos_ray);
        }
      }
      vis.cells = cv::boundingRect(vis.wide_grid);
    });
    auto candidate_bytes = [&](const cv::Rect& cells) {
      return double(cells.width) * cell * cells.height * cell *
             PlaneCandidates::kCandidateBytesPerTexel;
    };
    double bytes = fixed;
    for (const Visibility& vis : seen) bytes += candidate_bytes(vis.cells);
    out.views_per_cell = 0;
    if (bytes > max_bytes && !stitch) {
      // Still over the limit without stitching: each visibility cell keeps only its best views
      // (below), as few as fit, down to kViewsPerCell's last; only then is the texel coarsened. A
      // texel's texture comes from its few finest, most frontal views (§4, select.compose), and C
      // and the occluder check need a handful, not the 13th-finest of a ground seen by a hundred
      // photos; a coarser texel loses detail everywhere.
      constexpr int kViewsPerCell[] = {16, 8, 4};
      constexpr int kLevels = std::size(kViewsPerCell);
      // Per view and level, the bounding box of the cells it keeps.
      std::vector<std::array<cv::Rect, kLevels>> boxes(views.size());
      // The views that see cell (gx, gy), in the order they are kept: first those that
      // select.compose could give its texels (seen within the texel angle, at least
      // compose_min_resolution of the finest there), most frontal first; then the others seen
      // within the texel angle, finest first; then those seen only at a grazing angle, finest
      // first. Ranked by resolution alone, a ground kept 4 views per cell lost 0.003 held-out
      // SSIM on the block: the most frontal view that composing prefers was often not among them.
      struct Ranked {
        int group;
        float key;
        size_t view;
      };
      std::vector<Ranked> here;
      auto rank_cell = [&](int gx, int gy) {
        here.clear();
        float finest = 0;
        for (size_t k = 0; k < views.size(); ++k)
          if (seen[k].grid.at<uchar>(gy, gx))
            finest = std::max(finest, seen[k].resolution.at<float>(gy, gx));
        const float floor = static_cast<float>(o.compose_min_resolution) * finest;
        for (size_t k = 0; k < views.size(); ++k) {
          if (!seen[k].wide_grid.at<uchar>(gy, gx)) continue;
          const float res = seen[k].resolution.at<float>(gy, gx);
          if (!seen[k].grid.at<uchar>(gy, gx))
            here.push_back({2, -res, k});
          else if (res >= floor)
            here.push_back({0, -seen[k].cos_angle.at<float>(gy, gx), k});
          else
            here.push_back({1, -res, k});
        }
        std::stable_sort(here.begin(), here.end(), [](const Ranked& a, const Ranked& b) {
          return a.group != b.group ? a.group < b.group : a.key < b.key;
        });
      };
      for (int gy = 0; gy < gh; ++gy)
        for (int gx = 0; gx < gw; ++gx) {
          rank_cell(gx, gy);
          for (size_t r = 0; r < here.size(); ++r)
            for (int l = 0; l < kLevels; ++l)
              if (int(r) < kViewsPerCell[l]) boxes[here[r].view][l] |= cv::Rect(gx, gy, 1, 1);
        }
      int level = kLevels - 1;
      std::array<double, kLevels> pruned{};
      for (int l = 0; l < kLevels; ++l) {
        pruned[l] = fixed;
        for (size_t k = 0; k < views.size(); ++k) pruned[l] += candidate_bytes(boxes[k][l]);
      }
      for (int l = 0; l < kLevels; ++l)
        if (pruned[l] <= max_bytes) {
          level = l;
          break;
        }
      const int keep_views = kViewsPerCell[level];
      size_t removed = 0;
      for (int gy = 0; gy < gh; ++gy)
        for (int gx = 0; gx < gw; ++gx) {
          rank_cell(gx, gy);
          for (size_t r = keep_views; r < here.size(); ++r, ++removed) {
            Visibility& vis = seen[here[r].view];
            vis.grid.at<uchar>(gy, gx) = vis.wide_grid.at<uchar>(gy, gx) = 0;
            vis.resolution.at<float>(gy, gx) = vis.cos_angle.at<float>(gy, gx) = 0;
          }
        }
      for (size_t k = 0; k < views.size(); ++k) seen[k].cells = boxes[k][level];
      if (removed) out.views_per_cell = keep_views;
      bytes = pruned[level];
    }
    out.estimated_bytes = static_cast<size_t>(bytes);
    if (bytes <= max_bytes || attempt >= 9) break;
    shrink(bytes);
  }
  const double raster_texels = double(out.raster.width) * out.raster.height;
  out.estimated_raster_bytes =
      static_cast<size_t>(raster_texels * PlaneCandidates::kRasterBytesPerTexel);
  out.estimated_stitch_bytes =
      stitch ? static_cast<size_t>(raster_texels * PlaneCandidates::kStitchBytesPerTexel) : 0;
  if (!out.texel_limit.empty())
    spdlog::debug("plane {}: texel {} (limited by {})", plane.id, texel, out.texel_limit);
  if (out.views_per_cell)
    spdlog::debug("plane {}: {} best views kept per cell (memory)", plane.id, out.views_per_cell);
  if (gate) {
    const auto waiting = std::chrono::steady_clock::now();
    out.admitted = gate->Admit(out.estimated_bytes);
    out.admission_wait_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - waiting).count();
  }
  const PlaneRaster& R = out.raster;
  out.region = PlaneRegion(plane, R);
  const double region_texels = std::max(1, cv::countNonZero(out.region));
  std::vector<ProjectedImage> images(views.size());
  std::vector<bool> keep(views.size(), false);
  // How each view's photo is sampled: decoded at the reduction that keeps at least one photo
  // pixel per texel along the viewing direction (where the footprint is longest), then
  // area-correct minification: blurred by the remaining scale across the viewing direction
  // (where a texel spans the most pixels) before sampling; along it an oblique photo is
  // magnified. Blurring by the along scale left oblique photos aliased across, and aliasing
  // raises G (§4), so view selection favoured oblique photos.
  struct Sampling {
    int reduction = 1;
    double blur_sigma = 0;
  };
  std::vector<Sampling> sampling(views.size());
  for (size_t k = 0; k < views.size(); ++k) {
    const double cos_centre = std::max(views[k].cos_angle, 0.1);
    const double pixels_per_texel = texel * views[k].focal * cos_centre / views[k].distance;
    int reduction = 1;
    while (reduction < 8 && pixels_per_texel / (2 * reduction) >= 1.0) reduction *= 2;
    const double remaining = pixels_per_texel / cos_centre / reduction;
    sampling[k] = {reduction, remaining > 1.2 ? 0.5 * std::sqrt(remaining * remaining - 1) : 0.0};
  }
  // Each worker takes, of the views not taken yet, the first whose photo the cache holds now,
  // else the first whose photo no plane is decoding (decoded here, beside the other decodes),
  // else one another plane is decoding (waited for). Planes sharing photos ask for them in the
  // same index order: with a cache smaller than a plane's photos, each plane evicted what the
  // next wanted first (the cache's classic loop), and nearly every photo was decoded again for
  // every plane; and two planes starting together waited for each other's decodes with a core
  // idle. The projections do not depend on the order.
  std::mutex taking;
  std::vector<bool> taken(views.size(), false);
  auto take = [&]() -> std::optional<size_t> {
    std::lock_guard<std::mutex> lock(taking);
    std::optional<size_t> best;
    auto best_rank = PhotoCache::Availability::kBeingDecoded;
    for (size_t k = 0; k < views.size(); ++k) {
      if (taken[k]) continue;
      const auto rank = photos->Available(views[k].index, sampling[k].reduction);
      if (!best || rank < best_rank) best = k, best_rank = rank;
      if (rank == PhotoCache::Availability::kCached) break;
    }
    if (best) taken[*best] = true;
    return best;
  };
  auto project_view = [&](size_t k) {
    const View& v = scene.views[views[k].index];
    const Eigen::Vector3d C = v.Center();
    const cv::Mat grid = seen[k].grid, wide_grid = seen[k].wide_grid;
    const cv::Mat resolution = seen[k].resolution, cos_angle = seen[k].cos_angle;
    seen[k] = Visibility();
    auto to_texels = [&](const cv::Mat& g) {
      cv::Mat m;
      cv::resize(g, m, cv::Size(gw * cell, gh * cell), 0, 0, cv::INTER_NEAREST);
      return cv::Mat(m(cv::Rect(0, 0, R.width, R.height)) & out.region);
    };
    cv::Mat wide = to_texels(wide_grid);
    const double fraction = cv::countNonZero(wide) / region_texels;
    if (fraction < std::max(o.min_visible_fraction, 1e-9)) {
      spdlog::debug("plane {}: {} sees {:.4f} of it, below views.min_visible_fraction", plane.id,
                    v.name, fraction);
      return;
    }
    // What the candidate keeps: the bounding box of what it sees, grown by kRoiPadding texels
    // (the erosion and Sobel of view selection's G, the occluders' cell grid read no further).
    constexpr int kRoiPadding = 4;
    cv::Rect roi = cv::boundingRect(wide);
    roi = cv::Rect(roi.x - kRoiPadding, roi.y - kRoiPadding, roi.width + 2 * kRoiPadding,
                   roi.height + 2 * kRoiPadding) &
          cv::Rect(0, 0, R.width, R.height);
    cv::Mat mask = to_texels(grid)(roi).clone();
    wide = wide(roi).clone();
    const auto photo = photos->Get(views[k].index, sampling[k].reduction);
    // Homography from continuous texel coordinates to continuous photo pixels (Eq.: x ~ K [R|t]
    // X).
    Eigen::Matrix3d A;
    A.col(0) = v.R * (texel * R.u);
    A.col(1) = v.R * (-texel * R.v);
    A.col(2) = v.R * R.corner + v.t;
    const Eigen::Matrix3d H = photo->camera.CalibrationMatrix() * A;
    Eigen::Matrix3d shift_in = Eigen::Matrix3d::Identity(), shift_out = Eigen::Matrix3d::Identity();
    shift_in(0, 2) = shift_in(1, 2) = 0.5;     // OpenCV texel index -> continuous
    shift_out(0, 2) = shift_out(1, 2) = -0.5;  // continuous pixel -> OpenCV index
    const Eigen::Matrix3d M = shift_out * H * shift_in;
    ProjectedImage& p = images[k];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) p.texel_to_pixel(i, j) = M(i, j);
    p.reduction = sampling[k].reduction;
    p.blur_sigma = sampling[k].blur_sigma;
    cv::Mat inside;
    Warp(*photo, p, roi, &p.image, &inside);
    mask &= inside;
    wide &= inside;
    p.view_index = views[k].index;
    p.name = v.name;
    p.offset = roi.tl();
    p.mask = mask;
    if (cv::norm(wide, mask, cv::NORM_INF) > 0) p.grazing = wide;
    p.resolution = resolution;
    p.cos_angle = cos_angle;
    p.resolution_cell = cell;
    p.visible_fraction = fraction;
    p.direction = (views[k].looked_at - C).normalized();
    p.gsd = views[k].gsd;
    keep[k] = true;
  };
  auto project_views = [&] {
    const int workers =
        std::min<int>(static_cast<int>(views.size()), tbb::this_task_arena::max_concurrency());
    tbb::parallel_for(0, workers, [&](int) {
      while (const std::optional<size_t> k = take()) project_view(*k);
    });
  };
  // The plane holds its admission from here on: its thread, waiting for the projections, must
  // not start another plane, which could wait at the gate for this one.
  tbb::this_task_arena::isolate(project_views);
  for (size_t k = 0; k < views.size(); ++k)
    if (keep[k]) out.images.push_back(std::move(images[k]));
  return out;
}

}  // namespace twintex
