// OUT/work/ of `twintex texture`: one entry per plane (texture, masks, raster, report entry),
// written and removed whole (atlas/plane_texture_cache), and read only by a run whose key is
// the same: the content of everything a plane's result depends on. Stages then run separately,
// shards and MPI ranks share one store, and an interrupted run resumes.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "twintex/atlas/plane_texture_cache.h"
#include "twintex/scene/scene.h"
#include "twintex/scene/scene_loader.h"

namespace twintex {

// What the per-plane results depend on: the twintex build, the configuration file's bytes (the
// defaults when none), the excluded views and every input file (calibration, each photo and mask,
// proxy, occluder mesh, and `more_inputs`: the MMRP model when it inpaints) by path, size and
// modification time, and `settings` (command-line options that change the planes: --up); as
// hex of a SHA-256 digest.
std::string PlaneStoreKey(const Scene& scene, const SceneInput& input,
                          const std::vector<bool>& excluded,
                          const std::filesystem::path& config_file,
                          const std::vector<std::filesystem::path>& more_inputs = {},
                          const std::string& settings = "");

class PlaneStore {
 public:
  // The marker file that makes a folder a plane store (resumable, never a user's folder).
  static constexpr char kMarker[] = ".twintex-work";

  PlaneStore(std::filesystem::path dir, std::string key);

  // Whether `dir` holds a plane store.
  static bool IsStore(const std::filesystem::path& dir);
  // Creates the folder and its marker; InputError naming the folder when it cannot.
  void Create() const;
  // Plane `id`'s result when present, complete and made with this key. A plane fitted to a
  // memory cap (`texel_limited_by: memory`, `stitch_skipped: memory` or
  // `views_per_cell_limit`, each with `memory_cap_mb`) counts only under the same cap.
  std::optional<CachedPlane> Read(int id, int memory_cap_mb) const;
  // Plane `id`'s result, replacing any entry of it.
  void Write(int id, const CachedPlane& plane) const;
  // Entries of any key in the folder (its marker not counted); of any store folder `dir`.
  size_t Entries() const { return Entries(dir_); }
  static size_t Entries(const std::filesystem::path& dir);

  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::string key_;
};

}  // namespace twintex
