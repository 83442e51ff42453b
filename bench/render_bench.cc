// Renderer speed: primary rays per second per core on a textured synthetic scene of ~10k
// triangles (issue #3: aim for millions), and synth photo throughput.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <random>

#include "twintex/render/renderer.h"
#include "twintex/synth/world.h"

namespace {
using namespace twintex;

const TexturedModel& Scene10k() {
  static const TexturedModel model = [] {
    std::mt19937 rng(3);
    synth::WorldOptions o;
    o.facade_texel = 0.03;
    synth::World w = synth::MakeWorld(synth::BlockSpecs(4, rng), o);
    synth::ModelBuilder all = w.buildings;
    all.Append(w.occluders);
    return all.model();
  }();
  return model;
}

// range(0): threads; range(1): 1 = adaptive supersampling (the default), 0 = every pixel 2x2
// (then rays/s counts exactly the primary rays traced).
void BM_PrimaryRays(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const bool adaptive = state.range(1) != 0;
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const Renderer renderer(Scene10k());
  const Camera cam = Camera::Pinhole(1000, 750, 800, 800, 500, 375);
  View v;
  const Eigen::Vector3d C(40, -45, 30), target(40, 15, 5);
  const Eigen::Vector3d z = (target - C).normalized(),
                        x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  v.R.row(0) = x;
  v.R.row(1) = z.cross(x);
  v.R.row(2) = z;
  v.t = -v.R * C;
  RenderOptions ro;
  ro.supersampling = 2;
  ro.adaptive = adaptive;
  for (auto _ : state)
    benchmark::DoNotOptimize(renderer.Render(cam, v, Eigen::Vector3d::Zero(), ro));
  const double pixels = 1000.0 * 750;
  state.counters["triangles"] = static_cast<double>(renderer.NumTriangles());
  state.counters["pixels_per_s"] =
      benchmark::Counter(pixels, benchmark::Counter::kIsIterationInvariantRate);
  if (!adaptive)
    state.counters["rays_per_s_per_core"] =
        benchmark::Counter(4 * pixels / threads, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PrimaryRays)
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
