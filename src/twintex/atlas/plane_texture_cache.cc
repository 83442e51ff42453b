#include "twintex/atlas/plane_texture_cache.h"

#include <fmt/format.h>

#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>

namespace twintex {
namespace fs = std::filesystem;
namespace {

fs::path File(const fs::path& work, int id, const char* what) {
  return work / fmt::format("plane_{:04d}_{}", id, what);
}

void WriteAtomically(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  fs::path tmp = path;
  tmp += ".tmp";
  write(tmp);
  fs::rename(tmp, path);
}

nlohmann::json ToJson(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}
Eigen::Vector3d FromJson(const nlohmann::json& j) {
  return Eigen::Vector3d(j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>());
}

}  // namespace

void WriteCachedPlane(const fs::path& work, int id, const std::string& key, const CachedPlane& p) {
  fs::create_directories(work);
  const bool textured = !p.texture.image.empty();
  if (textured) {
    for (const auto& entry :
         {std::pair<const char*, const cv::Mat*>{"texture.png", &p.texture.image},
          {"observed.png", &p.texture.observed},
          {"region.png", &p.texture.region},
          {"inpainted.png", &p.texture.inpainted}}) {
      // Not a structured binding: clang 14 (the sanitizer build) cannot capture those.
      const char* what = entry.first;
      const cv::Mat* image = entry.second;
      if (image->empty()) continue;
      WriteAtomically(File(work, id, what), [&](const fs::path& tmp) {
        if (!cv::imwrite(tmp.string() + ".png", *image))
          throw std::runtime_error("cannot write " + tmp.string());
        fs::rename(tmp.string() + ".png", tmp);
      });
    }
  }
  const PlaneRaster& r = p.texture.raster;
  const nlohmann::json meta = {{"key", key},
                               {"plane", id},
                               {"textured", textured},
                               {"report", p.report},
                               {"raster",
                                {{"corner", ToJson(r.corner)},
                                 {"u", ToJson(r.u)},
                                 {"v", ToJson(r.v)},
                                 {"normal", ToJson(r.normal)},
                                 {"texel", r.texel},
                                 {"width", r.width},
                                 {"height", r.height}}}};
  // The JSON goes last: its presence marks the entry complete.
  WriteAtomically(File(work, id, "result.json"), [&](const fs::path& tmp) {
    std::ofstream out(tmp);
    out << meta.dump(1);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  });
}

std::optional<CachedPlane> ReadCachedPlane(const fs::path& work, int id, const std::string& key) {
  std::ifstream in(File(work, id, "result.json"));
  if (!in) return std::nullopt;
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(in);
    if (meta.at("key") != key || meta.at("plane") != id) return std::nullopt;
    CachedPlane p;
    p.report = meta.at("report");
    p.texture.plane = id;
    const auto& r = meta.at("raster");
    p.texture.raster.corner = FromJson(r.at("corner"));
    p.texture.raster.u = FromJson(r.at("u"));
    p.texture.raster.v = FromJson(r.at("v"));
    p.texture.raster.normal = FromJson(r.at("normal"));
    p.texture.raster.texel = r.at("texel");
    p.texture.raster.width = r.at("width");
    p.texture.raster.height = r.at("height");
    if (meta.at("textured")) {
      p.texture.image = cv::imread(File(work, id, "texture.png").string(), cv::IMREAD_COLOR);
      p.texture.observed =
          cv::imread(File(work, id, "observed.png").string(), cv::IMREAD_GRAYSCALE);
      p.texture.region = cv::imread(File(work, id, "region.png").string(), cv::IMREAD_GRAYSCALE);
      if (p.texture.image.empty() || p.texture.observed.empty() || p.texture.region.empty())
        return std::nullopt;
      if (fs::exists(File(work, id, "inpainted.png")))
        p.texture.inpainted =
            cv::imread(File(work, id, "inpainted.png").string(), cv::IMREAD_GRAYSCALE);
    }
    return p;
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;  // damaged entry: recompute
  }
}

}  // namespace twintex
