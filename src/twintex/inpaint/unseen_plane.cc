#include "twintex/inpaint/unseen_plane.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "twintex/inpaint/patch_offsets.h"
#include "twintex/views/projected_image.h"

namespace twintex {

int SiblingTexture(const Plane& plane, const std::vector<const Plane*>& planes,
                   const std::vector<const PlaneTexture*>& textures) {
  int best = -1;
  double best_cos = -1, best_area = -1;
  for (size_t i = 0; i < textures.size(); ++i) {
    const double c = std::abs(plane.normal.dot(planes[i]->normal));
    // Orientation classes: within ~25 degrees counts as the same; then the largest plane.
    const bool same = c >= 0.9, best_same = best_cos >= 0.9;
    if (best < 0 || (same && !best_same) ||
        (same == best_same && (same ? planes[i]->area > best_area : c > best_cos)))
      best = static_cast<int>(i), best_cos = c, best_area = planes[i]->area;
  }
  return best_cos >= 0.9 ? best : -1;
}

namespace {

// A texture for a plane no photo sees: at `texel` (coarser if the plane would not fit in
// max_size), nothing observed, every texel of the region to be made up; the image still black.
PlaneTexture MadeUpTexture(const Plane& plane, double texel, int max_size) {
  const double extent = std::max(plane.max.x() - plane.min.x(), plane.max.y() - plane.min.y());
  PlaneTexture t;
  t.plane = plane.id;
  t.raster = MakePlaneRaster(plane, std::max(texel, extent / max_size), 0);
  t.region = PlaneRegion(plane, t.raster);
  t.observed = cv::Mat(t.region.size(), CV_8UC1, cv::Scalar(0));
  t.inpainted = t.region.clone();
  t.image = cv::Mat(t.region.size(), CV_8UC3, cv::Scalar::all(0));
  return t;
}

}  // namespace

PlaneTexture FlatUnseenPlane(const Plane& plane, const cv::Scalar& colour, double texel,
                             int max_size, nlohmann::json* report) {
  PlaneTexture t = MadeUpTexture(plane, texel, max_size);
  t.image.setTo(colour, t.region);
  *report = {{"backend", "mean colour"},
             {"filled_texels", cv::countNonZero(t.region)},
             {"unobserved_texels", cv::countNonZero(t.region)},
             {"colour_bgr", {colour[0], colour[1], colour[2]}}};
  return t;
}

PlaneTexture SynthesizeUnseenPlane(const Plane& plane, const PlaneTexture& sibling, int sibling_id,
                                   int max_size, nlohmann::json* report) {
  PlaneTexture t = MadeUpTexture(plane, sibling.raster.texel, max_size);
  const double texel = t.raster.texel;
  // The source: the sibling's filled part (its region's bounding box), resampled to our texel.
  const cv::Rect box = cv::boundingRect(sibling.region);
  cv::Mat source = sibling.image(box).clone();
  const double scale = sibling.raster.texel / texel;
  if (std::abs(scale - 1) > 1e-6)
    cv::resize(source, source,
               cv::Size(std::max(1, int(std::lround(source.cols * scale))),
                        std::max(1, int(std::lround(source.rows * scale)))),
               0, 0, cv::INTER_AREA);
  // Tile by whole periods of the facade's repetitions (horizontal, vertical), where found.
  const cv::Mat all(source.size(), CV_8UC1, cv::Scalar(255));
  const std::vector<cv::Point> lattice =
      LatticeOffsets(DominantOffsets(source, all, PatchOffsetOptions{}), {0, M_PI / 2}, 1);
  int px = 0, py = 0;
  for (const cv::Point& o : lattice) {
    if (px == 0 && o.x != 0 && std::abs(o.y) <= std::abs(o.x) / 10) px = std::abs(o.x);
    if (py == 0 && o.y != 0 && std::abs(o.x) <= std::abs(o.y) / 10) py = std::abs(o.y);
  }
  const int tw = px > 0 ? std::max(px, source.cols / px * px) : source.cols;
  const int th = py > 0 ? std::max(py, source.rows / py * py) : source.rows;
  for (int y = 0; y < t.image.rows; ++y) {
    const int from_bottom = (t.image.rows - 1 - y) % th;
    const int sy = source.rows - 1 - from_bottom;
    for (int x = 0; x < t.image.cols; ++x)
      if (t.region.at<uchar>(y, x))
        t.image.at<cv::Vec3b>(y, x) = source.at<cv::Vec3b>(std::max(0, sy), x % tw);
  }
  *report = {{"synthesized_from", sibling_id},
             {"tile_texels", {tw, th}},
             {"period_texels", {px, py}},
             {"filled_texels", cv::countNonZero(t.region)},
             {"unobserved_texels", cv::countNonZero(t.region)},
             {"backend", "sibling tiling"}};
  return t;
}

PlaneTexture TextureUnseenPlane(const Plane& plane, const std::vector<const Plane*>& planes,
                                const std::vector<const PlaneTexture*>& textures, int max_size,
                                nlohmann::json* report) {
  const int s = SiblingTexture(plane, planes, textures);
  if (s >= 0)
    return SynthesizeUnseenPlane(plane, *textures[s], textures[s]->plane, max_size, report);
  cv::Scalar sum = cv::Scalar::all(0);
  double count = 0, texel = 0;
  for (const PlaneTexture* t : textures) {
    const double n = cv::countNonZero(t->observed);
    sum += cv::mean(t->image, t->observed) * n, count += n;
    texel = std::max(texel, t->raster.texel);
  }
  return FlatUnseenPlane(plane, sum / std::max(1.0, count), texel, max_size, report);
}

}  // namespace twintex
