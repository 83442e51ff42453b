// The per-plane results of `twintex texture` in OUT/work/, so that stages can run separately and
// an interrupted run resumes: texture, observed mask, region mask, raster and report entry.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "twintex/atlas/atlas.h"

namespace twintex {

struct CachedPlane {
  PlaneTexture texture;  // texture.image empty when no view saw the plane
  nlohmann::json report;
};

// Writes plane `id`'s result atomically (temporary names, then renamed). `key` identifies the
// inputs and parameters; a later read with another key ignores the entry.
void WriteCachedPlane(const std::filesystem::path& work, int id, const std::string& key,
                      const CachedPlane& plane);

// The cached result of plane `id` if present, complete and made with the same `key`.
std::optional<CachedPlane> ReadCachedPlane(const std::filesystem::path& work, int id,
                                           const std::string& key);

}  // namespace twintex
