#include "twintex/inpaint/unseen_plane.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>

#include "twintex/inpaint/patch_offsets.h"
#include "twintex/inpaint/structure_inpaint.h"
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

// `texel`, coarser where the plane would not fit in max_size texels a side.
double UnseenTexel(const Plane& plane, double texel, int max_size) {
  const double extent = std::max(plane.max.x() - plane.min.x(), plane.max.y() - plane.min.y());
  return std::max(texel, extent / max_size);
}

// A texture for a plane no photo sees: at `texel` (coarser if the plane would not fit in
// max_size), nothing observed, every texel of the region to be made up; the image still black.
PlaneTexture MadeUpTexture(const Plane& plane, double texel, int max_size) {
  PlaneTexture t;
  t.plane = plane.id;
  t.raster = MakePlaneRaster(plane, UnseenTexel(plane, texel, max_size), 0);
  t.region = PlaneRegion(plane, t.raster);
  t.observed = cv::Mat(t.region.size(), CV_8UC1, cv::Scalar(0));
  t.inpainted = t.region.clone();
  t.image = cv::Mat(t.region.size(), CV_8UC3, cv::Scalar::all(0));
  return t;
}

// The fallback of a plane with no sibling: the mean observed colour of all textures, at the
// coarsest of their texels.
struct FlatFill {
  cv::Scalar colour;
  double texel = 0;
};
FlatFill MeanObservedColour(const std::vector<const PlaneTexture*>& textures) {
  cv::Scalar sum = cv::Scalar::all(0);
  double count = 0, texel = 0;
  for (const PlaneTexture* t : textures) {
    const double n = cv::countNonZero(t->observed);
    sum += cv::mean(t->image, t->observed) * n, count += n;
    texel = std::max(texel, t->raster.texel);
  }
  return {sum / std::max(1.0, count), texel};
}

// The period within `reach` of `period` (0: none) at which `image` best matches itself shifted
// along x (or y): the least mean squared difference over the overlap, the nearest on a tie.
int RefinePeriod(const cv::Mat& image, int period, int reach, bool vertical) {
  if (period <= 0) return 0;
  const int n = vertical ? image.rows : image.cols;
  int best = period;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int d = 0; d <= reach; ++d)
    for (const int p : {period - d, period + d}) {
      if (p < 1 || p >= n) continue;
      const cv::Rect a =
          vertical ? cv::Rect(0, 0, image.cols, n - p) : cv::Rect(0, 0, n - p, image.rows);
      const cv::Rect b =
          vertical ? cv::Rect(0, p, image.cols, n - p) : cv::Rect(p, 0, n - p, image.rows);
      const double cost = cv::norm(image(a), image(b), cv::NORM_L2SQR) / double(a.area());
      if (cost < best_cost) best_cost = cost, best = p;
    }
  return best;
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

SiblingTile MakeSiblingTile(const PlaneTexture& sibling, double texel, cv::Size largest_target) {
  SiblingTile tile;
  // The source: the sibling's filled part (its region's bounding box), resampled to our texel.
  const cv::Rect box = cv::boundingRect(sibling.region);
  tile.source = sibling.image(box).clone();
  const double scale = sibling.raster.texel / texel;
  if (std::abs(scale - 1) > 1e-6)
    cv::resize(tile.source, tile.source,
               cv::Size(std::max(1, int(std::lround(tile.source.cols * scale))),
                        std::max(1, int(std::lround(tile.source.rows * scale)))),
               0, 0, cv::INTER_AREA);
  // Tile by whole periods of the facade's repetitions (horizontal, vertical), where found.
  const cv::Mat& source = tile.source;
  tile.width = source.cols, tile.height = source.rows;
  // A period p <= n leaves a tile of max(p, n / p * p) > n / 2 texels: a target no larger than
  // half the source copies it whole whatever the periods, so the search (most of the unseen
  // planes' time: a 2732 x 1046 sibling took 0.6 s) is not made.
  if (largest_target.width <= source.cols / 2 && largest_target.height <= source.rows / 2)
    return tile;
  // The search runs where the structure inpainting runs its own, on the source halved down to
  // its coarsest level (at most coarse_size a side), and each period found is refined at full
  // size: herz-jesu-P8's 505 x 1152 sibling took 1.6 s of the atlas stage searched at full size.
  const StructureInpaintOptions coarsest;
  cv::Mat small = source;
  int factor = 1;
  while (std::max(small.cols, small.rows) > coarsest.coarse_size &&
         std::min(small.cols, small.rows) > 4 * PatchOffsetOptions{}.patch) {
    cv::resize(small, small, cv::Size((small.cols + 1) / 2, (small.rows + 1) / 2), 0, 0,
               cv::INTER_AREA);
    factor *= 2;
  }
  const cv::Mat all(small.size(), CV_8UC1, cv::Scalar(255));
  const std::vector<cv::Point> lattice =
      LatticeOffsets(DominantOffsets(small, all, PatchOffsetOptions{}), {0, M_PI / 2}, 1);
  int& px = tile.period_x;
  int& py = tile.period_y;
  for (const cv::Point& o : lattice) {
    if (px == 0 && o.x != 0 && std::abs(o.y) <= std::abs(o.x) / 10) px = std::abs(o.x);
    if (py == 0 && o.y != 0 && std::abs(o.x) <= std::abs(o.y) / 10) py = std::abs(o.y);
  }
  if (factor > 1) {
    px = RefinePeriod(source, px * factor, factor, /*vertical=*/false);
    py = RefinePeriod(source, py * factor, factor, /*vertical=*/true);
  }
  tile.width = px > 0 ? std::max(px, source.cols / px * px) : source.cols;
  tile.height = py > 0 ? std::max(py, source.rows / py * py) : source.rows;
  return tile;
}

PlaneTexture TileUnseenPlane(const Plane& plane, const SiblingTile& tile, double texel,
                             int sibling_id, int max_size, nlohmann::json* report) {
  PlaneTexture t = MadeUpTexture(plane, texel, max_size);
  const cv::Mat& source = tile.source;
  const int tw = tile.width, th = tile.height;
  for (int y = 0; y < t.image.rows; ++y) {
    const int from_bottom = (t.image.rows - 1 - y) % th;
    const int sy = source.rows - 1 - from_bottom;
    for (int x = 0; x < t.image.cols; ++x)
      if (t.region.at<uchar>(y, x))
        t.image.at<cv::Vec3b>(y, x) = source.at<cv::Vec3b>(std::max(0, sy), x % tw);
  }
  *report = {{"synthesized_from", sibling_id},
             {"tile_texels", {tw, th}},
             {"period_texels", {tile.period_x, tile.period_y}},
             {"filled_texels", cv::countNonZero(t.region)},
             {"unobserved_texels", cv::countNonZero(t.region)},
             {"backend", "sibling tiling"}};
  return t;
}

PlaneTexture SynthesizeUnseenPlane(const Plane& plane, const PlaneTexture& sibling, int sibling_id,
                                   int max_size, nlohmann::json* report) {
  const double texel = UnseenTexel(plane, sibling.raster.texel, max_size);
  const PlaneRaster raster = MakePlaneRaster(plane, texel, 0);
  return TileUnseenPlane(plane,
                         MakeSiblingTile(sibling, texel, cv::Size(raster.width, raster.height)),
                         texel, sibling_id, max_size, report);
}

PlaneTexture TextureUnseenPlane(const Plane& plane, const std::vector<const Plane*>& planes,
                                const std::vector<const PlaneTexture*>& textures, int max_size,
                                nlohmann::json* report) {
  const int s = SiblingTexture(plane, planes, textures);
  if (s >= 0)
    return SynthesizeUnseenPlane(plane, *textures[s], textures[s]->plane, max_size, report);
  const FlatFill flat = MeanObservedColour(textures);
  return FlatUnseenPlane(plane, flat.colour, flat.texel, max_size, report);
}

std::vector<PlaneTexture> TextureUnseenPlanes(const std::vector<const Plane*>& unseen,
                                              const std::vector<const Plane*>& planes,
                                              const std::vector<const PlaneTexture*>& textures,
                                              int max_size, std::vector<nlohmann::json>* reports) {
  // Unseen planes of one orientation share a sibling (the largest such plane): its tile, whose
  // repetition search costs most, is made once per sibling and texel, and the planes in
  // parallel. The textures are the same as TextureUnseenPlane's plane by plane (a report's
  // periods may not be: a small plane's tile is searched when a large one shares it).
  std::vector<int> sibling(unseen.size());
  std::vector<double> texel(unseen.size());
  std::map<std::pair<int, double>, SiblingTile> tiles;
  std::map<std::pair<int, double>, cv::Size> largest_target;
  for (size_t k = 0; k < unseen.size(); ++k) {
    sibling[k] = SiblingTexture(*unseen[k], planes, textures);
    if (sibling[k] < 0) continue;
    texel[k] = UnseenTexel(*unseen[k], textures[sibling[k]]->raster.texel, max_size);
    tiles.try_emplace({sibling[k], texel[k]});
    const PlaneRaster raster = MakePlaneRaster(*unseen[k], texel[k], 0);
    cv::Size& largest = largest_target[{sibling[k], texel[k]}];
    largest = {std::max(largest.width, raster.width), std::max(largest.height, raster.height)};
  }
  std::vector<std::pair<const std::pair<int, double>, SiblingTile>*> to_make;
  for (auto& entry : tiles) to_make.push_back(&entry);
  tbb::parallel_for(size_t(0), to_make.size(), [&](size_t i) {
    const auto& [s, t] = to_make[i]->first;
    to_make[i]->second = MakeSiblingTile(*textures[s], t, largest_target.at({s, t}));
  });
  const bool any_flat = std::find(sibling.begin(), sibling.end(), -1) != sibling.end();
  const FlatFill flat = any_flat ? MeanObservedColour(textures) : FlatFill{};
  std::vector<PlaneTexture> out(unseen.size());
  reports->resize(unseen.size());
  tbb::parallel_for(size_t(0), unseen.size(), [&](size_t k) {
    const int s = sibling[k];
    out[k] = s >= 0
                 ? TileUnseenPlane(*unseen[k], tiles.at({s, texel[k]}), texel[k],
                                   textures[s]->plane, max_size, &(*reports)[k])
                 : FlatUnseenPlane(*unseen[k], flat.colour, flat.texel, max_size, &(*reports)[k]);
  });
  return out;
}

}  // namespace twintex
