#include "twintex/pipeline/plane_store.h"

#include "twintex/io/content_key.h"
#include "twintex/io/file_util.h"

namespace twintex {
namespace fs = std::filesystem;

std::string PlaneStoreKey(const Scene& scene, const SceneInput& input,
                          const std::vector<bool>& excluded, const fs::path& config_file,
                          const std::vector<fs::path>& more_inputs, const std::string& settings) {
  ContentKey key;
  key.AddExecutable();
  key.Add(config_file.empty() ? std::string("defaults") : ReadFileBytes(config_file, true));
  std::string views;
  for (bool e : excluded) views += e ? '1' : '0';
  key.Add(views);
  key.AddFile(scene.cameras_path);
  for (const View& v : scene.views) key.AddFile(v.image_path);
  key.Add("masks");
  for (const View& v : scene.views)
    if (!v.mask_path.empty()) key.Add(v.name), key.AddFile(v.mask_path);
  key.AddFile(scene.mesh_path);
  key.Add("occluders");
  if (!input.occluder_mesh.empty()) key.AddFile(input.occluder_mesh);
  for (const fs::path& f : more_inputs) key.Add("input"), key.AddFile(f);
  if (!settings.empty()) key.Add("settings"), key.Add(settings);
  return key.Hex();
}

PlaneStore::PlaneStore(fs::path dir, std::string key)
    : dir_(std::move(dir)), key_(std::move(key)) {}

bool PlaneStore::IsStore(const fs::path& dir) { return HasOutputMarker(dir, kMarker); }

void PlaneStore::Create() const {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw InputError(dir_, "cannot create folder: " + ec.message());
  if (!IsStore(dir_)) WriteOutputMarker(dir_, kMarker);
}

std::optional<CachedPlane> PlaneStore::Read(int id, int memory_cap_mb) const {
  std::optional<CachedPlane> cached = ReadCachedPlane(dir_, id, key_);
  if (cached && cached->report.contains("memory_cap_mb") &&
      cached->report.value("memory_cap_mb", -1) != memory_cap_mb)
    cached.reset();
  return cached;
}

void PlaneStore::Write(int id, const CachedPlane& plane) const {
  WriteCachedPlane(dir_, id, key_, plane);
}

size_t PlaneStore::Entries(const fs::path& dir) {
  std::error_code ec;
  size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != kMarker) ++entries;
  return entries;
}

}  // namespace twintex
