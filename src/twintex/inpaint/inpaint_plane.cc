#include "twintex/inpaint/inpaint_plane.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <optional>

namespace twintex {

std::optional<cv::Rect> HoleCrop(const cv::Mat& hole, const cv::Mat& known, int reach) {
  const cv::Rect box = cv::boundingRect(hole);
  if (box.empty()) return std::nullopt;
  const cv::Rect crop =
      cv::Rect(box.x - reach, box.y - reach, box.width + 2 * reach, box.height + 2 * reach) &
      cv::Rect(0, 0, hole.cols, hole.rows);
  if (4 * double(crop.area()) > double(hole.total())) return std::nullopt;
  if (cv::countNonZero(known(crop)) < 4 * cv::countNonZero(hole(crop))) return std::nullopt;
  return crop;
}

nlohmann::json InpaintPlaneTexture(PlaneTexture* t, const InpaintOptions& o) {
  const cv::Mat known = (t->observed != 0) & (t->region != 0);
  const cv::Mat hole = (t->region != 0) & (t->observed == 0);
  const int holes = cv::countNonZero(hole), region = cv::countNonZero(t->region);
  nlohmann::json r = {{"backend", ToString(o.backend)},
                      {"unobserved_texels", holes},
                      {"unobserved_fraction", region ? double(holes) / region : 0.0}};
  if (holes == 0) {
    t->inpainted = cv::Mat(t->image.size(), CV_8UC1, cv::Scalar(0));
    r["filled_texels"] = 0;
    return r;
  }
  if (cv::countNonZero(known) == 0) {
    t->inpainted = cv::Mat(t->image.size(), CV_8UC1, cv::Scalar(0));
    r["filled_texels"] = 0;
    r["skipped"] = "no observed texel to fill from";
    return r;
  }
  const std::vector<double> directions =
      o.UsesLineDirections() ? DetectLineDirections(t->image, known) : std::vector<double>{};
  // The structure backend searches the whole image it is given for its repetitions and refines
  // them level by level over it: for a few small holes (slivers along a wall's foot) that was
  // 0.1 s a plane for a few hundred texels. Each is filled from a crop around it instead
  // (HoleCrops); a large hole still sees the whole plane.
  const std::optional<cv::Rect> crop =
      o.backend == InpaintBackend::kStructure
          ? HoleCrop(hole, known, std::max(32, o.structure.coarse_size / 2))
          : std::nullopt;
  InpaintResult result;
  if (!crop) {
    result = Inpaint(t->image, known, o, directions, hole);
    t->image = result.image;
  } else {
    const cv::Rect c = *crop;
    result = Inpaint(t->image(c).clone(), known(c).clone(), o, directions, hole(c).clone());
    result.image.copyTo(t->image(c), hole(c));
  }
  t->inpainted = hole;
  r["filled_texels"] = holes;
  if (crop) r["crop"] = {crop->x, crop->y, crop->width, crop->height};
  r["seconds"] = result.seconds;
  std::vector<double> degrees;
  for (double d : directions) degrees.push_back(d * 180 / M_PI);
  r["directions_deg"] = degrees;
  if (o.backend == InpaintBackend::kStructure)
    r["structure"] = {{"levels", result.structure.levels},
                      {"candidate_shifts", result.structure.offsets.size()},
                      {"parts", result.structure.parts},
                      {"label_energy_before", result.structure.label_energy_before},
                      {"label_energy_after", result.structure.label_energy_after}};
  if (o.backend == InpaintBackend::kMmrp)
    r["mmrp"] = {{"model", MmrpModelPath(o.mmrp)},
                 {"windows", result.mmrp.windows},
                 {"model_evaluations", result.mmrp.model_evaluations},
                 {"max_downscale", result.mmrp.max_downscale},
                 {"mmni", o.mmrp.mmni}};
  return r;
}

}  // namespace twintex
