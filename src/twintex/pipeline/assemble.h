// The end of `twintex texture`: the finished planes' textures (held within the memory budget,
// the rest read back from the plane store), textures for the planes no photo sees, the atlases
// and model files, and report.json.
#pragma once

#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <vector>

#include "twintex/atlas/atlas.h"
#include "twintex/pipeline/plane_store.h"
#include "twintex/pipeline/texture_pipeline.h"

namespace twintex {

// Finished planes' textures, position k for the k-th plane textured: held in memory while they
// fit in `budget_bytes`, beyond that left in the plane store until the model is made (bounded
// memory: a large model's textures never all sit in memory beside the planes in flight).
class FinishedTextures {
 public:
  FinishedTextures(size_t count, size_t budget_bytes);
  // Safe from parallel tasks. A texture not held must be in the store (or empty: unseen).
  void Put(size_t k, PlaneTexture&& texture);
  // Whether position k has a photo texture.
  bool photo_textured(size_t k) const { return photo_textured_[k] != 0; }
  bool any_photo_textured() const;
  // Bytes held in memory (at most the budget).
  size_t held_bytes();
  // Every texture, those not held read back from `store` (`ids[k]` is position k's plane id);
  // the number read back in `read_back`. InputError when one went missing.
  std::vector<PlaneTexture> TakeAll(const PlaneStore& store, const std::vector<int>& ids,
                                    int memory_cap_mb, size_t* read_back);

 private:
  std::vector<PlaneTexture> textures_;
  std::vector<char> photo_textured_;  // bytes: written from parallel tasks
  size_t budget_bytes_, held_bytes_ = 0;
  std::mutex mutex_;
};

// The proxy's planes `plane_indices` (into prepared.planes) with `textures` (one per index,
// empty where no photo sees the plane) as a textured model: with inpainting on, the unseen
// planes get a texture synthesised from their most similar textured plane (its report entry
// in `reports` gets "inpaint"); then the atlases. `textured` counts the planes in the model.
TexturedModel AssembleModel(const PreparedScene& prepared, const std::vector<size_t>& plane_indices,
                            std::vector<PlaneTexture> textures, const TextureConfig& config,
                            std::vector<nlohmann::json>* reports, size_t* textured);

// report.json's summary of the planes' entries: the stages run and the mean selected views.
nlohmann::json RunSummary(const std::vector<nlohmann::json>& reports, const TextureConfig& config);

// model.obj/.mtl with its atlas PNGs, and model.glb, into `dir`; with the selection order known,
// model_selection_K.png beside each atlas K (8-bit, PlaneTexture::selection_rank per texel).
void WriteModel(const std::filesystem::path& dir, const TexturedModel& model);
// cameras.json into `dir`: every view's pinhole camera and pose as the run used them (poses
// refined in memory included), in the model's local frame, and whether it was held out. For
// viewers (twintex view); the frame is the GLB's "proxy" node's (docs/conventions.md).
void WriteCameras(const std::filesystem::path& dir, const Scene& scene,
                  const std::vector<bool>& excluded);
// report.json into `dir`.
void WriteReport(const std::filesystem::path& dir, const nlohmann::json& report);

}  // namespace twintex
