// Mesh loading speed: a 1M-face mesh must load in under 2 s (issue #2).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "twintex/io/mesh_io.h"

namespace {
namespace fs = std::filesystem;

// A grid of n x n quads split into 2 triangles each.
twintex::PolygonMesh Grid(int n) {
  twintex::PolygonMesh m;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) m.vertices.emplace_back(x * 0.01, y * 0.01, 0.001 * ((x * y) % 7));
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const uint32_t a = y * (n + 1) + x, b = a + 1, c = a + n + 2, d = a + n + 1;
      const uint32_t t1[3] = {a, b, c}, t2[3] = {a, c, d};
      m.AddFace(t1);
      m.AddFace(t2);
    }
  return m;
}

fs::path MeshFile(const std::string& name) {
  static const twintex::PolygonMesh mesh = Grid(708);  // 1,002,528 triangles
  const fs::path path = fs::temp_directory_path() / ("twintex_bench_" + name);
  if (!fs::exists(path)) {
    if (name.ends_with(".obj"))
      twintex::WriteObj(path, mesh);
    else if (name.find("ascii") != std::string::npos)
      twintex::WritePly(path, mesh, twintex::PlyFormat::kAscii, false);
    else
      twintex::WritePly(path, mesh, twintex::PlyFormat::kBinaryLittleEndian, false);
  }
  return path;
}

void Load(benchmark::State& state, const std::string& name) {
  const fs::path path = MeshFile(name);
  size_t faces = 0;
  for (auto _ : state) faces = twintex::ReadMesh(path).NumFaces();
  state.counters["faces"] = static_cast<double>(faces);
}

void BM_ReadPlyBinary(benchmark::State& s) { Load(s, "1m_binary.ply"); }
void BM_ReadPlyAscii(benchmark::State& s) { Load(s, "1m_ascii.ply"); }
void BM_ReadObj(benchmark::State& s) { Load(s, "1m.obj"); }
BENCHMARK(BM_ReadPlyBinary)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadPlyAscii)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadObj)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
