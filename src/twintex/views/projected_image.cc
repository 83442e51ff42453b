#include "twintex/views/projected_image.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace twintex {

std::string ViewOptions::Check() const {
  if (!(max_view_angle_deg > 0 && max_view_angle_deg <= 90)) return "views.max_view_angle_deg must be in (0, 90]";
  if (!(max_texel_angle_deg > 0 && max_texel_angle_deg <= 90)) return "views.max_texel_angle_deg must be in (0, 90]";
  if (!(max_distance_factor > 0) || !(max_texel_distance_factor > 0)) return "distance factors must be positive";
  if (!(min_visible_fraction >= 0 && min_visible_fraction < 1)) return "views.min_visible_fraction must be in [0, 1)";
  if (!(texel_size >= 0)) return "views.texel_size must be >= 0";
  if (max_texture_size < 16 || max_texture_size > 32768) return "views.max_texture_size must be 16..32768";
  if (visibility_cell < 1 || visibility_cell > 64) return "views.visibility_cell must be 1..64";
  return {};
}

namespace {

struct ViewGeometry {
  size_t index;
  double distance, cos_angle, gsd;
};

PlaneRaster MakeRaster(const Plane& plane, double texel) {
  PlaneRaster r;
  r.u = plane.u;
  r.v = plane.v;
  r.normal = plane.normal;
  r.texel = texel;
  r.width = std::max(1, static_cast<int>(std::ceil((plane.max.x() - plane.min.x()) / texel)));
  r.height = std::max(1, static_cast<int>(std::ceil((plane.max.y() - plane.min.y()) / texel)));
  r.corner = plane.ToWorld({plane.min.x(), plane.max.y()});
  return r;
}

}  // namespace

PlaneCandidates FindCandidates(const Plane& plane, const Scene& scene, const std::vector<bool>& excluded,
                               const RayCaster& occluders, double scene_scale, PhotoCache* photos,
                               const ViewOptions& o) {
  PlaneCandidates out;
  const Eigen::Vector3d centre = plane.ToWorld(0.5 * (plane.min + plane.max));
  const double cos_view = std::cos(o.max_view_angle_deg * M_PI / 180);
  const double cos_texel = std::cos(o.max_texel_angle_deg * M_PI / 180);
  // View-level filters: in front of the plane, viewing angle, distance, plane in the frustum.
  std::vector<ViewGeometry> views;
  for (size_t i = 0; i < scene.views.size(); ++i) {
    if (i < excluded.size() && excluded[i]) continue;
    const View& v = scene.views[i];
    const Camera cam = scene.CameraOf(v).UndistortedPinhole();
    const Eigen::Vector3d C = v.Center();
    const Eigen::Vector3d to_plane = centre - C;
    const double dist = to_plane.norm();
    const double cos_angle = -to_plane.dot(plane.normal) / dist;
    if (plane.normal.dot(C) - plane.offset <= 0) continue;  // behind the plane
    if (cos_angle < cos_view || dist > o.max_distance_factor * scene_scale) continue;
    bool any_in_frustum = false;
    for (const auto& loop : plane.loops)
      for (const auto& p : loop) {
        const auto px = v.Project(cam, plane.ToWorld(p));
        if (px && px->x() >= 0 && px->y() >= 0 && px->x() < cam.width && px->y() < cam.height) any_in_frustum = true;
      }
    const auto pc = v.Project(cam, centre);
    if (pc && pc->x() >= 0 && pc->y() >= 0 && pc->x() < cam.width && pc->y() < cam.height) any_in_frustum = true;
    if (!any_in_frustum) continue;
    views.push_back({i, dist, cos_angle, dist / (cam.FocalX() * std::max(cos_angle, 0.1))});
  }
  // Texel size: given, or the median ground sampling distance of the candidates; capped so that
  // the texture fits max_texture_size.
  double texel = o.texel_size;
  if (texel <= 0) {
    std::vector<double> gsd;
    for (const auto& g : views) gsd.push_back(g.gsd);
    if (gsd.empty()) gsd.push_back(scene_scale / 1024);
    std::nth_element(gsd.begin(), gsd.begin() + gsd.size() / 2, gsd.end());
    texel = gsd[gsd.size() / 2];
  }
  const double extent = std::max(plane.max.x() - plane.min.x(), plane.max.y() - plane.min.y());
  texel = std::max(texel, extent / o.max_texture_size);
  out.raster = MakeRaster(plane, texel);
  const PlaneRaster& R = out.raster;
  out.region = cv::Mat(R.height, R.width, CV_8UC1, cv::Scalar(0));
  tbb::parallel_for(0, R.height, [&](int r) {
    for (int c = 0; c < R.width; ++c)
      if (plane.Contains(plane.ToPlane(R.TexelCenter(c, r)))) out.region.at<uchar>(r, c) = 255;
  });
  const double region_texels = std::max(1, cv::countNonZero(out.region));
  // Per-texel visibility on a coarse grid of cells, then projection.
  const int cell = o.visibility_cell;
  const int gw = (R.width + cell - 1) / cell, gh = (R.height + cell - 1) / cell;
  std::vector<ProjectedImage> images(views.size());
  std::vector<bool> keep(views.size(), false);
  tbb::parallel_for(size_t(0), views.size(), [&](size_t k) {
    const View& v = scene.views[views[k].index];
    const Camera cam = scene.CameraOf(v).UndistortedPinhole();
    const Eigen::Vector3d C = v.Center();
    cv::Mat grid(gh, gw, CV_8UC1, cv::Scalar(0));
    for (int gy = 0; gy < gh; ++gy)
      for (int gx = 0; gx < gw; ++gx) {
        const int c = std::min(gx * cell + cell / 2, R.width - 1), r = std::min(gy * cell + cell / 2, R.height - 1);
        const Eigen::Vector3d X = R.TexelCenter(c, r);
        const auto px = v.Project(cam, X);
        if (!px || px->x() < 0 || px->y() < 0 || px->x() >= cam.width || px->y() >= cam.height) continue;
        const Eigen::Vector3d ray = X - C;
        const double dist = ray.norm();
        if (-ray.dot(R.normal) / dist < cos_texel || dist > o.max_texel_distance_factor * scene_scale) continue;
        // Occluded when anything is hit before the texel (the plane itself is not reached).
        const double tol = std::max(1e-3 * dist, 1e-4 * scene_scale);
        if (std::isfinite(occluders.FirstHit(C.cast<float>(), (ray / dist).cast<float>(), 0,
                                             static_cast<float>(dist - tol))))
          continue;
        grid.at<uchar>(gy, gx) = 255;
      }
    cv::Mat mask;
    cv::resize(grid, mask, cv::Size(gw * cell, gh * cell), 0, 0, cv::INTER_NEAREST);
    mask = mask(cv::Rect(0, 0, R.width, R.height)) & out.region;
    const double fraction = cv::countNonZero(mask) / region_texels;
    if (fraction < std::max(o.min_visible_fraction, 1e-9)) return;
    // Decode at the reduction that keeps at least one photo pixel per texel.
    const double pixels_per_texel = texel / views[k].gsd;
    int reduction = 1;
    while (reduction < 8 && pixels_per_texel / (2 * reduction) >= 1.0) reduction *= 2;
    const auto photo = photos->Get(views[k].index, reduction);
    // Homography from continuous texel coordinates to continuous photo pixels (Eq.: x ~ K [R|t] X).
    Eigen::Matrix3d A;
    A.col(0) = v.R * (texel * R.u);
    A.col(1) = v.R * (-texel * R.v);
    A.col(2) = v.R * R.corner + v.t;
    const Eigen::Matrix3d H = photo->camera.CalibrationMatrix() * A;
    Eigen::Matrix3d shift_in = Eigen::Matrix3d::Identity(), shift_out = Eigen::Matrix3d::Identity();
    shift_in(0, 2) = shift_in(1, 2) = 0.5;     // OpenCV texel index -> continuous
    shift_out(0, 2) = shift_out(1, 2) = -0.5;  // continuous pixel -> OpenCV index
    const Eigen::Matrix3d M = shift_out * H * shift_in;
    cv::Mat Mcv(3, 3, CV_64F);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Mcv.at<double>(i, j) = M(i, j);
    // Area-correct minification: blur by the remaining scale before sampling.
    cv::Mat source = photo->image;
    const double remaining = pixels_per_texel / reduction;
    if (remaining > 1.2) cv::GaussianBlur(source, source, cv::Size(), 0.5 * std::sqrt(remaining * remaining - 1));
    ProjectedImage& p = images[k];
    cv::warpPerspective(source, p.image, Mcv, cv::Size(R.width, R.height),
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT);
    p.view_index = views[k].index;
    p.name = v.name;
    p.mask = mask;
    p.visible_fraction = fraction;
    p.direction = (centre - C).normalized();
    p.gsd = views[k].gsd;
    keep[k] = true;
  });
  for (size_t k = 0; k < views.size(); ++k)
    if (keep[k]) out.images.push_back(std::move(images[k]));
  return out;
}

}  // namespace twintex
