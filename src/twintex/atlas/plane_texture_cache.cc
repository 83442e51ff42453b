#include "twintex/atlas/plane_texture_cache.h"

#include <fmt/format.h>

#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <string_view>

#include "twintex/io/file_util.h"
#include "twintex/io/png_encode.h"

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

// The pictures of an entry, in the order they are written.
constexpr const char* kPictures[] = {"texture.png", "observed.png", "region.png", "inpainted.png",
                                     "selection.png"};

}  // namespace

void WriteCachedPlane(const fs::path& work, int id, const std::string& key, const CachedPlane& p) {
  fs::create_directories(work);
  // An entry is written and removed whole: first the old one stops being an entry (its JSON
  // goes), then every picture of it goes, then the new pictures and last the new JSON. A
  // picture the new entry does not have (an inpainted mask, with inpainting now off) can
  // then never be read with it.
  std::error_code ec;
  fs::remove(File(work, id, "result.json"), ec);
  for (const char* what : kPictures) fs::remove(File(work, id, what), ec);
  const bool textured = !p.texture.image.empty();
  nlohmann::json files = nlohmann::json::object();
  if (textured) {
    const cv::Mat* images[] = {&p.texture.image, &p.texture.observed, &p.texture.region,
                               &p.texture.inpainted, &p.texture.selection_rank};
    for (size_t i = 0; i < std::size(kPictures); ++i) {
      const cv::Mat& image = *images[i];
      if (image.empty()) continue;
      const fs::path path = File(work, id, kPictures[i]);
      const std::vector<unsigned char> png = EncodePng(image);
      WriteFileAtomically(path,
                          std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
      files[kPictures[i]] = fs::file_size(path);
    }
  }
  const PlaneRaster& r = p.texture.raster;
  const nlohmann::json meta = {{"key", key},
                               {"plane", id},
                               {"textured", textured},
                               {"files", files},  // each picture's size in bytes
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
      // Only the entry's own pictures, each as large as when written and of the raster's size.
      const nlohmann::json& files = meta.at("files");
      cv::Mat* images[] = {&p.texture.image, &p.texture.observed, &p.texture.region,
                           &p.texture.inpainted, &p.texture.selection_rank};
      for (size_t i = 0; i < std::size(kPictures); ++i) {
        const bool required = i < 3;
        if (!files.contains(kPictures[i])) {
          if (required) return std::nullopt;
          continue;
        }
        const fs::path path = File(work, id, kPictures[i]);
        std::error_code ec;
        if (fs::file_size(path, ec) != files.at(kPictures[i]).get<uintmax_t>() || ec)
          return std::nullopt;
        *images[i] = cv::imread(path.string(), i == 0 ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
        if (images[i]->cols != p.texture.raster.width || images[i]->rows != p.texture.raster.height)
          return std::nullopt;
      }
    }
    return p;
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;  // damaged entry: recompute
  }
}

}  // namespace twintex
