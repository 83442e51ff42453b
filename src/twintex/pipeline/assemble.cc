#include "twintex/pipeline/assemble.h"

#include <fmt/format.h>
#include <fmt/os.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <string_view>

#include "twintex/inpaint/unseen_plane.h"
#include "twintex/io/file_util.h"
#include "twintex/io/model_io.h"
#include "twintex/io/png_encode.h"

namespace twintex {
namespace fs = std::filesystem;

FinishedTextures::FinishedTextures(size_t count, size_t budget_bytes)
    : textures_(count), photo_textured_(count, 0), budget_bytes_(budget_bytes) {}

void FinishedTextures::Put(size_t k, PlaneTexture&& texture) {
  photo_textured_[k] = !texture.image.empty();
  const size_t bytes = texture.image.total() * 8;  // image, masks, texel sources
  std::lock_guard lock(mutex_);
  if (held_bytes_ + bytes <= budget_bytes_) textures_[k] = std::move(texture), held_bytes_ += bytes;
}

bool FinishedTextures::any_photo_textured() const {
  return std::any_of(photo_textured_.begin(), photo_textured_.end(), [](char t) { return t; });
}

size_t FinishedTextures::held_bytes() {
  std::lock_guard lock(mutex_);
  return held_bytes_;
}

std::vector<PlaneTexture> FinishedTextures::TakeAll(const PlaneStore& store,
                                                    const std::vector<int>& ids, int memory_cap_mb,
                                                    size_t* read_back) {
  *read_back = 0;
  for (size_t k = 0; k < textures_.size(); ++k) {
    if (!photo_textured_[k] || !textures_[k].image.empty()) continue;
    ++*read_back;
    auto cached = store.Read(ids[k], memory_cap_mb);
    if (!cached)
      throw InputError(store.dir(), fmt::format("plane {}'s result went missing", ids[k]));
    textures_[k] = std::move(cached->texture);
  }
  held_bytes_ = 0;
  return std::move(textures_);
}

TexturedModel AssembleModel(const PreparedScene& prepared, const std::vector<size_t>& plane_indices,
                            std::vector<PlaneTexture> textures, const TextureConfig& config,
                            std::vector<nlohmann::json>* reports, size_t* textured) {
  const std::vector<Plane>& planes = prepared.planes;
  // Planes no photo sees: synthesised from the most similar textured plane.
  if (config.inpaint_enabled) {
    std::vector<const Plane*> seen_planes, unseen_planes;
    std::vector<const PlaneTexture*> seen;
    std::vector<size_t> unseen;
    for (size_t k = 0; k < plane_indices.size(); ++k)
      if (!textures[k].image.empty())
        seen_planes.push_back(&planes[plane_indices[k]]), seen.push_back(&textures[k]);
      else
        unseen.push_back(k), unseen_planes.push_back(&planes[plane_indices[k]]);
    if (!seen.empty() && !unseen.empty()) {
      std::vector<nlohmann::json> unseen_reports;
      std::vector<PlaneTexture> made_up =
          TextureUnseenPlanes(unseen_planes, seen_planes, seen,
                              prepared.view_options.max_texture_size, &unseen_reports);
      for (size_t i = 0; i < unseen.size(); ++i) {
        textures[unseen[i]] = std::move(made_up[i]);
        (*reports)[unseen[i]]["inpaint"] = std::move(unseen_reports[i]);
      }
      spdlog::info(
          "{} plane(s) no photo sees: textured from similar planes (report.json: "
          "inpaint.synthesized_from)",
          unseen.size());
    }
  }
  std::vector<PlaneTexture> kept;
  for (PlaneTexture& t : textures)
    if (!t.image.empty()) kept.push_back(std::move(t));
  textures.clear();
  *textured = kept.size();
  const Scene& scene = *prepared.scene;
  TexturedModel model = PackAtlases(*scene.mesh, planes, kept, scene.origin, config.atlas);
  model.up = prepared.up;
  return model;
}

nlohmann::json RunSummary(const std::vector<nlohmann::json>& reports, const TextureConfig& config) {
  size_t selected = 0, with_views = 0;
  for (const auto& r : reports)
    if (r.contains("selected")) selected += r["selected"].size(), ++with_views;
  return {{"stages",
           fmt::format("planes, view selection, {}, {}atlas",
                       config.stitch.enabled ? "line-guided stitching with illumination adjustment"
                                             : "overlay (stitch.enabled: false)",
                       config.inpaint_enabled
                           ? "inpainting (" + ToString(config.inpaint.backend) + "), "
                           : "")},
          {"mean_selected_views", with_views ? double(selected) / with_views : 0.0}};
}

void WriteModel(const std::filesystem::path& dir, const TexturedModel& model) {
  const EncodedAtlases png = EncodeAtlases(model, dir / "model.glb");  // once for both files
  WriteTexturedObj(dir, "model", model, &png);
  WriteGlb(dir / "model.glb", model, &png);
  for (size_t k = 0; k < model.selection_atlases.size(); ++k) {
    const fs::path path = dir / fmt::format("model_selection_{}.png", k);
    const std::vector<unsigned char> png = EncodePng(model.selection_atlases[k]);
    WriteFileAtomically(path,
                        std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  }
}

void WriteCameras(const std::filesystem::path& dir, const Scene& scene,
                  const std::vector<bool>& excluded) {
  nlohmann::json views = nlohmann::json::array();
  for (size_t i = 0; i < scene.views.size(); ++i) {
    const View& v = scene.views[i];
    const Camera& c = scene.CameraOf(v);
    const Eigen::Vector3d center = v.Center();
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) rows.push_back({v.R(r, 0), v.R(r, 1), v.R(r, 2)});
    views.push_back({{"name", v.name},
                     {"width", c.width},
                     {"height", c.height},
                     {"fx", c.FocalX()},
                     {"fy", c.FocalY()},
                     {"cx", c.PrincipalX()},
                     {"cy", c.PrincipalY()},
                     {"center", {center.x(), center.y(), center.z()}},
                     {"R", rows},
                     {"held_out", i < excluded.size() && excluded[i]}});
  }
  const nlohmann::json j = {
      {"frame",
       "local: X_world = X_local + origin; x_cam = R X_local + t, t = -R center; pixels from "
       "the top-left, y down (COLMAP)"},
      {"origin", {scene.origin.x(), scene.origin.y(), scene.origin.z()}},
      {"views", views}};
  auto f = fmt::output_file((dir / "cameras.json").string());
  f.print("{}\n", j.dump(1));
}

void WriteReport(const std::filesystem::path& dir, const nlohmann::json& report) {
  auto f = fmt::output_file((dir / "report.json").string());
  f.print("{}\n", report.dump(2));
}

}  // namespace twintex
