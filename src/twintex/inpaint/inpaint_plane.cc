#include "twintex/inpaint/inpaint_plane.h"

#include <cmath>

namespace twintex {

nlohmann::json InpaintPlaneTexture(PlaneTexture* t, const InpaintOptions& o) {
  const cv::Mat known = (t->observed != 0) & (t->region != 0);
  const cv::Mat hole = (t->region != 0) & (t->observed == 0);
  const int holes = cv::countNonZero(hole), region = cv::countNonZero(t->region);
  nlohmann::json r = {{"backend", ToString(o.backend)},
                      {"unobserved_texels", holes},
                      {"unobserved_fraction", region ? double(holes) / region : 0.0}};
  t->inpainted = cv::Mat(t->image.size(), CV_8UC1, cv::Scalar(0));
  if (holes == 0) {
    r["filled_texels"] = 0;
    return r;
  }
  if (cv::countNonZero(known) == 0) {
    r["filled_texels"] = 0;
    r["skipped"] = "no observed texel to fill from";
    return r;
  }
  const std::vector<double> directions =
      o.UsesLineDirections() ? DetectLineDirections(t->image, known) : std::vector<double>{};
  const InpaintResult result = Inpaint(t->image, known, o, directions, hole);
  t->image = result.image;
  t->inpainted = hole;
  r["filled_texels"] = holes;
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
