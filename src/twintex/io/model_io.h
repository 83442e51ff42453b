// Textured model files: OBJ + MTL + PNG, and binary glTF (GLB) with embedded textures.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "twintex/core/textured_model.h"

namespace twintex {

// Each atlas page of `model` as the bytes of a PNG file, the pages encoded in parallel: given
// to WriteTexturedObj and WriteGlb, a page is encoded once for both (the same bytes). A page
// that cannot be encoded is an InputError naming `destination`, the file the bytes are for.
using EncodedAtlases = std::vector<std::vector<unsigned char>>;
EncodedAtlases EncodeAtlases(const TexturedModel& model, const std::filesystem::path& destination);

// Writes DIR/NAME.obj, DIR/NAME.mtl and DIR/NAME_atlas_K.png. Vertices in world coordinates
// (origin restored, 17 significant digits). UVs as stored (OBJ convention: v up). `png`: the
// atlases already encoded (EncodeAtlases); none: encoded here.
void WriteTexturedObj(const std::filesystem::path& dir, const std::string& name,
                      const TexturedModel& model, const EncodedAtlases* png = nullptr);

// Reads an OBJ with its MTL (map_Kd textures): materials in `usemtl` order. InputError on
// missing or unreadable files.
TexturedModel ReadTexturedObj(const std::filesystem::path& path);

// Reads a textured model by extension (.obj or .glb).
TexturedModel ReadTexturedModel(const std::filesystem::path& path);

// Writes a GLB: polygons triangulated, one primitive per atlas, flat normals, PNG textures in
// the binary chunk, unlit materials (KHR_materials_unlit). Float positions are relative to the
// local origin, which goes into the proxy node's translation, so georeferenced models keep
// precision. When `model.up` is set, a root node above it rotates that up to glTF's +y
// (docs/conventions.md). UVs are flipped to glTF's convention (origin top-left).
// `png` as for WriteTexturedObj.
void WriteGlb(const std::filesystem::path& path, const TexturedModel& model,
              const EncodedAtlases* png = nullptr);

// Reads a GLB written by WriteGlb (or any triangle glTF with TEXCOORD_0): triangles, UVs back in
// OBJ convention, decoded textures, origin from the first node's translation; in the scene's
// frame (a root rotation to y-up is not applied; `up` is read back from it). InputError on failure.
// Every index, offset and count is checked against the buffers, and positions and UVs must be
// finite: a malformed file is an InputError, never a crash.
TexturedModel ReadGlb(const std::filesystem::path& path);
TexturedModel ReadGlbFromMemory(std::string_view data, const std::filesystem::path& path);

}  // namespace twintex
