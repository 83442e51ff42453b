#include "twintex/pipeline/facade_dataset.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "twintex/core/error.h"
#include "twintex/io/file_util.h"
#include "twintex/pipeline/texture_pipeline.h"
#include "twintex/scene/photo_cache.h"
#include "twintex/views/projected_image.h"

namespace twintex {
namespace fs = std::filesystem;

std::string FacadeDatasetOptions::Check() const {
  if (size < 16 || size > 4096) return "--size must be in [16, 4096]";
  if (!(min_visible > 0 && min_visible <= 1)) return "min_visible must be in (0, 1]";
  if (!(min_sharpness >= 0)) return "min_sharpness must be >= 0";
  if (!(max_vegetation >= 0 && max_vegetation <= 1) || !(max_sky >= 0 && max_sky <= 1))
    return "max_vegetation and max_sky must be in [0, 1]";
  if (!(max_angle_deg > 0 && max_angle_deg < 90)) return "max_angle_deg must be in (0, 90)";
  return {};
}

CropScores ScoreCrop(const cv::Mat& bgr) {
  CV_Assert(bgr.type() == CV_8UC3);
  cv::Mat gray, laplacian, gradient;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  cv::Laplacian(gray, laplacian, CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(laplacian, mean, stddev);
  CropScores s;
  s.sharpness = stddev[0] * stddev[0];
  // Smoothness for sky: the local gradient magnitude (Sobel, 3x3) of the grey image.
  cv::Mat gx, gy;
  cv::Sobel(gray, gx, CV_32F, 1, 0);
  cv::Sobel(gray, gy, CV_32F, 0, 1);
  cv::magnitude(gx, gy, gradient);
  size_t vegetation = 0, sky = 0;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      const int b = p[0], g = p[1], r = p[2];
      if (2 * g - r - b > 20 && g >= r && g >= b) ++vegetation;
      if (b > r + 10 && b > g + 10 && (b + g + r) / 3 > 140 && gradient.at<float>(y, x) < 40) ++sky;
    }
  s.vegetation = double(vegetation) / bgr.total();
  s.sky = double(sky) / bgr.total();
  return s;
}

std::string RejectCrop(const CropScores& s, const FacadeDatasetOptions& o) {
  if (s.sharpness < o.min_sharpness) return "blurry";
  if (s.vegetation > o.max_vegetation) return "vegetation";
  if (s.sky > o.max_sky) return "sky";
  return {};
}

nlohmann::json BuildFacadeDataset(const std::vector<FacadeSceneInput>& scenes, const fs::path& out,
                                  const FacadeDatasetOptions& o,
                                  const std::function<void(size_t, size_t, size_t)>& progress) {
  if (const std::string e = o.Check(); !e.empty()) throw InputError("dataset", e);
  nlohmann::json crops = nlohmann::json::array();
  std::map<std::string, int> dropped;
  for (size_t si = 0; si < scenes.size(); ++si) {
    const FacadeSceneInput& s = scenes[si];
    const Scene scene = LoadScene(s.input);
    if (!scene.mesh) throw InputError(s.input.images, "the scene has no proxy mesh");
    std::vector<bool> excluded(scene.views.size(), false);
    const std::set<std::string> names(s.excluded_views.begin(), s.excluded_views.end());
    for (size_t v = 0; v < scene.views.size(); ++v)
      excluded[v] = names.count(scene.views[v].name) > 0;
    TextureConfig config;
    config.stitch.enabled = false;  // no stitching margin: crops of what the photo sees
    const PreparedScene prepared = PrepareScene(scene, nullptr, excluded, config);
    PhotoCache photos(scene, size_t(1) << 30);
    fs::create_directories(out / s.name);
    for (size_t pi = 0; pi < prepared.planes.size(); ++pi) {
      const Plane& plane = prepared.planes[pi];
      const PlaneCandidates c =
          FindCandidates(plane, scene, excluded, *prepared.occluders, prepared.scene_scale, &photos,
                         prepared.view_options);
      for (const ProjectedImage& p : c.images) {
        if (p.mask.empty() || cv::countNonZero(p.mask) == 0) continue;
        // At the photo's own resolution at most: a finer plane raster only interpolates it.
        const double scale = std::min(1.0, c.raster.texel / std::max(p.gsd, 1e-12));
        cv::Mat image = p.image, mask = p.mask != 0;
        if (scale < 1) {
          const cv::Size size(std::max(1, int(std::lround(image.cols * scale))),
                              std::max(1, int(std::lround(image.rows * scale))));
          cv::Mat mask_float;
          cv::resize(image, image, size, 0, 0, cv::INTER_AREA);
          mask.convertTo(mask_float, CV_32F, 1.0 / 255);
          cv::resize(mask_float, mask_float, size, 0, 0, cv::INTER_AREA);
          mask = mask_float >= 0.999f;
        }
        const cv::Rect box = cv::boundingRect(mask);
        const View& view = scene.views[p.view_index];
        const Eigen::Vector3d centre = view.Center();
        int n = 0;
        for (int y = box.y; y + o.size <= box.br().y; y += o.size)
          for (int x = box.x; x + o.size <= box.br().x; x += o.size) {
            const cv::Rect r(x, y, o.size, o.size);
            if (cv::countNonZero(mask(r)) < o.min_visible * r.area()) {
              ++dropped["partly unseen"];
              continue;
            }
            // The angle at the crop's centre (raster texel coordinates at full resolution).
            const Eigen::Vector3d X =
                c.raster.TexelCenter(int(p.offset.x + (x + o.size / 2.0) / scale),
                                     int(p.offset.y + (y + o.size / 2.0) / scale));
            const double cos_angle = std::abs((centre - X).normalized().dot(c.raster.normal));
            if (cos_angle < std::cos(o.max_angle_deg * M_PI / 180)) {
              ++dropped["oblique"];
              continue;
            }
            const cv::Mat crop = image(r);
            const CropScores scores = ScoreCrop(crop);
            if (const std::string why = RejectCrop(scores, o); !why.empty()) {
              ++dropped[why];
              continue;
            }
            const std::string file = fmt::format(
                "{}/{}_p{}_{}.png", s.name, fs::path(view.name).stem().string(), plane.id, n++);
            std::vector<uchar> png;
            cv::imencode(".png", crop, png);
            WriteFileAtomically(
                out / file,
                std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
            crops.push_back({{"file", file},
                             {"scene", s.name},
                             {"view", view.name},
                             {"plane", plane.id},
                             {"texel_m", c.raster.texel / scale},
                             {"rect", {x, y, o.size, o.size}},
                             {"angle_deg", std::acos(std::min(1.0, cos_angle)) * 180 / M_PI},
                             {"sharpness", scores.sharpness},
                             {"vegetation", scores.vegetation},
                             {"sky", scores.sky}});
          }
      }
      if (progress) progress(si, pi + 1, prepared.planes.size());
    }
  }
  return {{"format", "twintex-facade-dataset"},
          {"size", o.size},
          {"filters",
           {{"min_visible", o.min_visible},
            {"min_sharpness", o.min_sharpness},
            {"max_vegetation", o.max_vegetation},
            {"max_sky", o.max_sky},
            {"max_angle_deg", o.max_angle_deg}}},
          {"crops", crops},
          {"dropped", dropped}};
}

}  // namespace twintex
