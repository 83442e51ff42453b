// Mesh files: PLY (ASCII, binary little/big endian) and OBJ, polygons kept as n-gons.
#pragma once

#include <filesystem>

#include "twintex/core/mesh.h"

namespace twintex {

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

// Reads PLY or OBJ (chosen by magic/extension), then drops degenerate faces (counted in
// `cleanup`). InputError on missing/empty/corrupt files, index out of range, or no faces.
PolygonMesh ReadMesh(const std::filesystem::path& path, MeshCleanupReport* cleanup = nullptr);

// Raw readers: no cleanup, no zero-face check.
PolygonMesh ReadPly(const std::filesystem::path& path);
PolygonMesh ReadObj(const std::filesystem::path& path);

// Writes positions and polygon faces (double precision when `double_precision`).
void WritePly(const std::filesystem::path& path, const PolygonMesh& mesh, PlyFormat format,
              bool double_precision = true);
// Untextured OBJ with one `g` per face group.
void WriteObj(const std::filesystem::path& path, const PolygonMesh& mesh);

}  // namespace twintex
