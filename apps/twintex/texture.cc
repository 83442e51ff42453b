// twintex texture: arguments and the recipe; each stage a library call (twintex/pipeline/).
#include <fmt/format.h>
#include <malloc.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>

#include "commands.h"
#include "twintex/core/memory_budget.h"
#include "twintex/core/progress.h"
#include "twintex/io/file_util.h"
#include "twintex/io/mesh_io.h"
#include "twintex/pipeline/assemble.h"
#include "twintex/pipeline/html_report.h"
#include "twintex/pipeline/plane_queue.h"
#include "twintex/pipeline/plane_store.h"
#include "twintex/pipeline/texture_config.h"
#include "twintex/pipeline/texture_pipeline.h"
#include "twintex/planes/plane.h"
#include "twintex/scene/photo_cache.h"
#include "twintex/stitch/pose_refinement.h"

namespace twintex::cli {
namespace fs = std::filesystem;
namespace {

// Whether glibc backs this process's heap with transparent huge pages (main.cc sets the
// tunable): the last glibc.malloc.hugetlb in GLIBC_TUNABLES, and not 0.
bool HeapHugePages() {
  const char* set = std::getenv("GLIBC_TUNABLES");
  const std::string tunables = set ? set : "", key = "glibc.malloc.hugetlb=";
  const size_t at = tunables.rfind(key);
  return at != std::string::npos && tunables.compare(at + key.size(), 1, "0") != 0;
}

std::vector<bool> ExcludedViews(const Scene& scene, const fs::path& file) {
  std::vector<bool> excluded(scene.views.size(), false);
  if (file.empty()) return excluded;
  const std::set<std::string> names = ReadViewList(file);
  size_t found = 0;
  for (size_t i = 0; i < scene.views.size(); ++i)
    if (names.count(scene.views[i].name)) excluded[i] = true, ++found;
  if (found != names.size())
    throw InputError(file, fmt::format("{} of {} listed views are not in the scene",
                                       names.size() - found, names.size()));
  return excluded;
}

// An output folder is new, empty, an earlier result (kOutputMarker: replaced only with
// --overwrite, or read by --stages atlas), or an interrupted run's work/ (resumed). Anything else
// is the user's and is never written into.
void CheckTextureOutput(const fs::path& out, const std::vector<fs::path>& inputs, bool overwrite,
                        const std::string& stages) {
  CheckOutputLocation(out, inputs);
  std::error_code ec;
  const bool resumable = PlaneStore::IsStore(out / "work");
  if (stages == "atlas" && !resumable)
    throw InputError(out / "work",
                     "no per-plane results to make the atlas from (run --stages "
                     "views first, with the same inputs and configuration)");
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec))
    throw InputError(out, "output exists and is a file, not a folder");
  if (HasOutputMarker(out)) {
    if (!overwrite && stages != "atlas")
      throw InputError(out, "output already exists (pass --overwrite to replace it)");
    return;
  }
  if (resumable || fs::is_empty(out, ec)) return;
  throw InputError(out, fmt::format("folder is not empty and holds no twintex result (no {}); "
                                    "choose a new or empty folder",
                                    kOutputMarker));
}

// Removes the output folder on failure when this run created it and no plane result is in it.
// A shard never removes it: another shard may be writing into it.
class OutputFolderGuard {
 public:
  OutputFolderGuard(fs::path out, bool shared) : out_(std::move(out)) {
    std::error_code ec;
    created_ = !shared && !fs::exists(out_, ec);
  }
  // Before an error after which nothing is worth keeping.
  void Discard() {
    std::error_code ec;
    if (created_) fs::remove_all(out_, ec);
  }
  // An interrupted run keeps work/ for resuming (InstallInterruptHandler's note says so).
  ~OutputFolderGuard() {
    if (!created_ || std::uncaught_exceptions() == 0) return;
    std::error_code ec;
    if (PlaneStore::Entries(out_ / "work") == 0) fs::remove_all(out_, ec);
  }

 private:
  fs::path out_;
  bool created_ = false;
};

// Positions into `ids` (plane ids), largest plane first; ties keep their order.
std::vector<size_t> LargestFirst(const std::vector<size_t>& ids, const std::vector<Plane>& planes) {
  std::vector<size_t> order(ids.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t i, size_t j) { return planes[ids[i]].area > planes[ids[j]].area; });
  return order;
}

// --shard K/N: this process textures the planes K, K + N, K + 2N, ... of the largest-first order.
struct Shard {
  size_t index = 0, count = 1;
};
Shard ParseShard(const std::string& text) {
  Shard s;
  const size_t slash = text.find('/');
  auto number = [&](std::string_view part, size_t* value) {
    if (part.empty() || part.size() > 9 ||
        part.find_first_not_of("0123456789") != std::string_view::npos)
      return false;
    *value = std::stoul(std::string(part));
    return true;
  };
  if (slash == std::string::npos || !number(std::string_view(text).substr(0, slash), &s.index) ||
      !number(std::string_view(text).substr(slash + 1), &s.count) || s.count == 0 ||
      s.index >= s.count)
    throw InputError("--shard", fmt::format("expected K/N with 0 <= K < N, got '{}'", text));
  return s;
}

// OUT/debug/plane_NNN_*: the pictures TexturePlane wrote for plane `id`.
void RemovePlanePictures(const fs::path& debug_dir, int id) {
  std::error_code ec;
  if (!fs::is_directory(debug_dir, ec)) return;
  const std::string prefix = fmt::format("plane_{:03d}_", id);
  std::vector<fs::path> stale;
  for (const auto& e : fs::directory_iterator(debug_dir, ec))
    if (e.path().filename().string().starts_with(prefix)) stale.push_back(e.path());
  for (const fs::path& p : stale) fs::remove(p, ec);
}

// The input to blame when no photo gave a texel: the exclusion list, or the calibration.
[[noreturn]] void ThrowNoTexture(const Scene& scene, const std::vector<bool>& excluded,
                                 const fs::path& exclude_file, size_t planes) {
  if (std::all_of(excluded.begin(), excluded.end(), [](bool e) { return e; }))
    throw InputError(exclude_file, fmt::format("every one of the {} views is excluded: no photo "
                                               "is left to texture the proxy",
                                               scene.views.size()));
  throw InputError(scene.cameras_path,
                   fmt::format("none of the {} photos sees any of the {} planes of the proxy "
                               "(are the calibration and the mesh in the same frame and units?)",
                               scene.views.size(), planes));
}

}  // namespace

void RegisterTexture(CLI::App* app) {
  auto* cmd = app->add_subcommand("texture", "Texture the proxy from the photos");
  struct Args {
    SceneArgs scene;
    fs::path out, config, exclude, occluder_mesh;
    std::string stages = "all", shard, up;
    int plane = -1;
    double memory_gb = 0;
    bool debug = false, overwrite = false, html_report = false, tiles = false;
    GeoArgs geo;
  };
  auto a = std::make_shared<Args>();
  a->scene.Add(cmd);
  cmd->add_option("--out", a->out, "Output folder (model.obj/.mtl/.png, model.glb, report.json)")
      ->required();
  cmd->add_option("--config", a->config, "YAML configuration (docs/config.md)");
  cmd->add_option("--exclude-views", a->exclude,
                  "File of view names never used (e.g. holdout.txt)");
  cmd->add_option("--occluder-mesh", a->occluder_mesh,
                  "Dense mesh that occludes as well (e.g. the MVS mesh)");
  cmd->add_option("--plane", a->plane, "Texture only this plane (debugging)");
  cmd->add_option("--stages", a->stages,
                  "views: per-plane candidates, selection and textures into OUT/work/ (resumable); "
                  "atlas: atlases and model files from OUT/work/; all: both")
      ->check(CLI::IsMember({"all", "views", "atlas"}));
  cmd->add_option("--shard", a->shard,
                  "K/N: texture only planes K, K+N, K+2N, ... (largest first) into OUT/work/, as "
                  "--stages views, for a run spread over N processes or machines sharing OUT; "
                  "then --stages atlas (docs/scale.md)");
  cmd->add_option("--memory", a->memory_gb,
                  fmt::format("GB: the run's memory budget (decoded photos, the planes in flight; "
                              "docs/scale.md). Default: a quarter of this machine's memory, 1 to "
                              "2 GB ({:.1f} here)",
                              MemoryBudget::DefaultBytes() / double(1 << 30)));
  cmd->add_option("--up", a->up,
                  "X,Y,Z: the scene's up direction (plane frames, the GLB's y-up rotation). "
                  "Default: estimated from the photos' orientation (docs/conventions.md)");
  cmd->add_flag("--debug", a->debug, "Write per-plane pictures to OUT/debug/");
  cmd->add_flag("--report", a->html_report,
                "Also write OUT/report.html, with the per-plane pictures (implies --debug)");
  cmd->add_flag("--tiles", a->tiles,
                "Also write OUT/tiles/tileset.json: the model as 3D Tiles 1.1 (docs/tiles.md)");
  a->geo.Add(cmd);
  cmd->add_flag("--overwrite", a->overwrite, "Replace an existing output folder");
  cmd->callback([a] {
    using clock = std::chrono::steady_clock;
    nlohmann::json timings;
    auto t0 = clock::now();
    auto lap = [&](const char* stage) {
      timings[stage] = std::chrono::duration<double>(clock::now() - t0).count();
      t0 = clock::now();
    };
    TextureConfig config = ReadTextureConfig(a->config);
    if (!a->up.empty()) config.up = ParseUp(a->up);
    // Before any work: a CRS PROJ does not know ends the run now.
    const Georeference geo = a->geo.Resolve();
    if (!a->tiles && (!a->geo.origin_text.empty() || !a->geo.crs_text.empty()))
      throw InputError(a->geo.origin_text.empty() ? "--crs" : "--origin",
                       "places the 3D Tiles output: pass --tiles as well");
    if (a->memory_gb != 0 && !(a->memory_gb >= 0.25 && a->memory_gb <= 1e6))
      throw InputError("--memory",
                       fmt::format("expected at least 0.25 (GB), got {}", a->memory_gb));
    const MemoryBudget budget{a->memory_gb > 0 ? static_cast<size_t>(a->memory_gb * (1 << 30))
                                               : MemoryBudget::DefaultBytes()};
    // A plane's working set stays within the planes' share and what it may borrow from the
    // photos' (its texel is coarsened to fit).
    config.views.max_plane_memory_mb =
        std::min<int>(config.views.max_plane_memory_mb, budget.largest_plane_bytes() >> 20);
    spdlog::debug("memory budget {}", budget.Describe());
    const Shard shard = a->shard.empty() ? Shard{} : ParseShard(a->shard);
    if (!a->shard.empty()) {
      if (a->stages == "atlas")
        throw InputError("--shard",
                         "a shard textures planes (--stages views); make the model with "
                         "--stages atlas alone once every shard has finished");
    }
    const std::string stages = a->shard.empty() ? a->stages : "views";
    // Under mpirun: the ranks share one queue of planes; rank 0 checks the output, refines the
    // poses, and makes the model from every rank's planes in OUT/work/ (docs/scale.md).
    PlaneQueue queue;
    const bool lead = queue.rank() == 0;
    if (queue.distributed() && !a->shard.empty())
      throw InputError("--shard", "an MPI job shares its planes itself: leave --shard out");
    SceneInput input = a->scene.Resolve();
    if (!a->occluder_mesh.empty()) input.occluder_mesh = a->occluder_mesh;
    std::vector<fs::path> inputs = a->scene.InputPaths(input);
    inputs.insert(inputs.end(), {a->config, a->exclude});
    if (lead) CheckTextureOutput(a->out, inputs, a->overwrite, stages);
    Scene scene = LoadScene(input);  // poses may be refined below, in memory only
    if (const auto masked = std::count_if(scene.views.begin(), scene.views.end(),
                                          [](const View& v) { return !v.mask_path.empty(); }))
      spdlog::info("{} of {} photos have a mask", masked, scene.views.size());
    if (!scene.mesh) throw InputError("--mesh", "texture needs a proxy mesh");
    const std::vector<bool> excluded = ExcludedViews(scene, a->exclude);
    lap("load");

    std::optional<PolygonMesh> dense;
    if (!input.occluder_mesh.empty()) dense = ReadMesh(input.occluder_mesh);
    PreparedScene prepared = PrepareScene(scene, dense ? &*dense : nullptr, excluded, config);
    const std::vector<Plane>& planes = prepared.planes;
    lap("planes");
    std::optional<PhotoCache> photo_cache;  // released before the model is made
    PhotoCache& photos = photo_cache.emplace(scene, budget.photo_bytes());
    // The photos' share grows by what the finished textures' share does not hold yet, and
    // shrinks by what a plane larger than the planes' share borrows from it.
    std::mutex photo_budget_mutex;
    size_t lent_to_planes = 0, textures_unused = budget.rest_bytes();
    auto set_photo_budget = [&](std::optional<size_t> lent, std::optional<size_t> unused) {
      std::lock_guard lock(photo_budget_mutex);
      if (lent) lent_to_planes = *lent;
      if (unused) textures_unused = *unused;
      photos.SetBudget(budget.photo_bytes() + textures_unused - lent_to_planes);
    };
    set_photo_budget(std::nullopt, std::nullopt);
    MemoryGate plane_gate(budget.plane_bytes(), budget.borrowable_bytes(),
                          [&](size_t lent) { set_photo_budget(lent, std::nullopt); });
    prepared.memory_gate = &plane_gate;
    if (config.stitch.enabled && config.poses.enabled && stages != "atlas") {
      if (lead) RefineScenePoses(&scene, &prepared, &photos, config);
      queue.BroadcastPoses(&scene, &prepared.refined, &prepared.boundary_agreement);
      lap("poses");
    }
    const std::vector<PoseRefinement>& poses = prepared.poses;

    std::vector<size_t> todo;
    for (const Plane& p : planes)
      if (a->plane < 0 || p.id == a->plane) todo.push_back(p.id);
    if (a->plane >= 0 && todo.empty())
      throw InputError("--plane",
                       fmt::format("no plane {} (the proxy has {})", a->plane, planes.size()));
    if (shard.count > 1) {
      // Largest first, dealt round: each shard gets a like share of the work.
      const std::vector<size_t> order = LargestFirst(todo, planes);
      std::vector<size_t> mine;
      for (size_t i = shard.index; i < order.size(); i += shard.count)
        mine.push_back(todo[order[i]]);
      todo = std::move(mine);
      std::sort(todo.begin(), todo.end());
      spdlog::info("shard {}/{}: {} of {} planes", shard.index, shard.count, todo.size(),
                   planes.size());
    }
    // The output folder: OUT/work/ holds per-plane results (kept for resuming); the model files
    // appear in OUT only when complete.
    std::vector<fs::path> model_files;
    if (const std::string model = config.MmrpModelFile(); !model.empty())
      model_files.push_back(model);
    const PlaneStore store(
        a->out / "work",
        PlaneStoreKey(scene, input, excluded, a->config, model_files,
                      a->up.empty() ? ""
                                    : fmt::format("up {:.17g} {:.17g} {:.17g}", config.up.x(),
                                                  config.up.y(), config.up.z())));
    const fs::path& work = store.dir();
    OutputFolderGuard out_guard(a->out, /*shared=*/!a->shard.empty() || queue.distributed());
    if (lead) store.Create();
    queue.Barrier();
    SetInterruptNote(
        fmt::format("per-plane results so far are kept in {}: the same command "
                    "resumes from them",
                    work.string()));
    const int memory_cap_mb = config.views.max_plane_memory_mb;
    const fs::path debug_dir = a->debug || a->html_report ? a->out / "debug" : fs::path();
    nlohmann::json mpi_report;  // rank 0 of an MPI job: what each rank did
    std::vector<nlohmann::json> reports(todo.size());
    std::atomic<size_t> reused{0};
    std::vector<char> handled(todo.size(), 0);  // by this process (bytes: parallel tasks)
    FinishedTextures textures(todo.size(), budget.rest_bytes());
    auto take = [&](size_t k, CachedPlane&& result) {
      reports[k] = std::move(result.report);
      textures.Put(k, std::move(result.texture));
      set_photo_budget(std::nullopt, budget.rest_bytes() - textures.held_bytes());
    };
    {
      // Under MPI each rank counts the planes handed out to all ranks (the shared queue's
      // position): its own share alone made the ETA as many times too long as there are ranks.
      Progress progress(queue.distributed()
                            ? fmt::format("texture: planes handed out to {} ranks (rank {})",
                                          queue.size(), queue.rank())
                            : std::string("texture: planes"),
                        todo.size(), "planes");
      // The largest plane first (it starts at once instead of ending the run alone on one
      // core), then planes that share photos with those just before (the photo cache serves
      // them); each driver below claims the next.
      std::vector<std::vector<size_t>> views_in_order;
      const std::vector<size_t> order = PhotoSharingOrder(
          prepared, todo, size_t(tbb::this_task_arena::max_concurrency()) * queue.size(),
          &views_in_order);
      photos.SetSchedule(views_in_order);
      queue.Start(order.size());
      // The next plane in `order`, textured or reused; false when none is left.
      auto texture_next_plane = [&]() -> bool {
        const std::optional<size_t> next = queue.Next();
        if (queue.distributed()) progress.Reach(next ? *next + 1 : todo.size());
        if (!next) return false;  // done, or another rank took the rest
        const size_t k = order[*next];
        handled[k] = 1;
        const Plane& plane = planes[todo[k]];
        auto cached = store.Read(plane.id, memory_cap_mb);
        // Pictures asked for: a plane whose entry has none (computed without --debug) is
        // computed again rather than shown without them.
        if (cached && !debug_dir.empty() && stages != "atlas" && !cached->texture.image.empty() &&
            !fs::exists(debug_dir / fmt::format("plane_{:03d}_texture.png", plane.id)))
          cached.reset();
        if (cached) {
          take(k, std::move(*cached));
          ++reused;
          if (!queue.distributed()) progress.Step();
          return true;
        }
        if (stages == "atlas")
          throw InputError(work, fmt::format("no result for plane {} (run --stages views "
                                             "first, with the same inputs and configuration)",
                                             plane.id));
        photos.Started(*next);
        // An earlier run's pictures of this plane are not this result's (OUT/debug then
        // holds only pictures of the entries in OUT/work).
        RemovePlanePictures(a->out / "debug", plane.id);
        PlaneResult result = TexturePlane(prepared, todo[k], config, &photos, debug_dir);
        photos.Finished(*next);
        CachedPlane finished{std::move(result.texture), std::move(result.report)};
        store.Write(plane.id, finished);
        take(k, std::move(finished));
        if (!queue.distributed()) progress.Step();
        return true;
      };
      // One driver per core, each taking planes until none is left: a plane waiting at the
      // memory gate suspends its driver, and the thread meanwhile works on the admitted
      // planes' parallel loops (MemoryGate). A parallel loop over the planes would start
      // another plane on it instead, which would wait at the gate too. A driver's error stops
      // the others before their next plane.
      tbb::task_group drivers;
      for (int i = 0; i < tbb::this_task_arena::max_concurrency(); ++i)
        drivers.run([&] {
          while (!tbb::is_current_task_group_canceling() && texture_next_plane()) {
          }
        });
      drivers.wait();
    }
    if (queue.distributed()) {
      queue.Barrier();
      const std::vector<double> per_rank_planes = queue.Gather(
                                    double(std::count(handled.begin(), handled.end(), 1))),
                                per_rank_decodes = queue.Gather(double(photos.decodes()));
      if (!lead) return;  // rank 0 makes the model
      // The other ranks' planes, from OUT/work/.
      for (size_t k = 0; k < todo.size(); ++k) {
        if (handled[k]) continue;
        auto cached = store.Read(planes[todo[k]].id, memory_cap_mb);
        if (!cached)
          throw InputError(work, fmt::format("no result for plane {} from the other ranks (is "
                                             "OUT on a file system every rank shares?)",
                                             planes[todo[k]].id));
        take(k, std::move(*cached));
      }
      mpi_report = {{"ranks", queue.size()},
                    {"planes_per_rank", per_rank_planes},
                    {"photo_decodes_per_rank", per_rank_decodes}};
    }
    // (A shard may hold only planes no photo sees; the atlas stage then judges the whole.)
    if (a->shard.empty() && !textures.any_photo_textured()) {
      out_guard.Discard();
      ThrowNoTexture(scene, excluded, a->exclude, todo.size());
    }
    lap("views");
    if (reused)
      spdlog::info("{} of {} planes reused from {}", reused.load(), todo.size(), work.string());
    if (stages == "views") {
      spdlog::info("per-plane results in {}; run with --stages atlas to make the model",
                   work.string());
      return;
    }
    // The photos are done with; the planes' textures not kept come back from OUT/work/.
    const size_t photo_decodes = photos.decodes();
    photo_cache.reset();
    // The process keeps freed memory for reuse (main.cc); the planes' buffers, scattered over
    // the heap, are handed back here, before the atlas's own (synthetic block, --memory 1: the
    // model was made at 1.65 GB without this, the planes had peaked at 1.37 GB; castle-P19:
    // 1101 MB resident before, 260 MB after).
    malloc_trim(0);
    size_t read_back = 0, textured = 0;
    std::vector<int> ids;
    for (size_t p : todo) ids.push_back(planes[p].id);
    const TexturedModel model =
        AssembleModel(prepared, todo, textures.TakeAll(store, ids, memory_cap_mb, &read_back),
                      config, &reports, &textured);
    lap("atlas");
    StagedOutputDir out(a->out / ".model", /*overwrite=*/true, /*marker=*/false);
    WriteModel(out.path(), model);
    WriteCameras(out.path(), scene, excluded);
    lap("write");

    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    nlohmann::json report = {{"planes", reports},
                             {"timings_s", timings},
                             {"peak_memory_mb", usage.ru_maxrss / 1024.0},
                             {"memory_budget",
                              {{"total_mb", budget.total_bytes >> 20},
                               {"photos_mb", budget.photo_bytes() >> 20},
                               {"planes_mb", budget.plane_bytes() >> 20},
                               {"planes_peak_admitted_mb", plane_gate.peak_admitted() >> 20},
                               {"textures_read_back", read_back}}},
                             {"photo_decodes", photo_decodes},
                             {"heap_huge_pages", HeapHugePages()}};
    report.update(RunSummary(reports, config));
    for (const PoseRefinement& p : poses) report["poses"].push_back(ToJson(p));
    report["planes_reused_from_work"] = reused.load();
    if (!mpi_report.is_null()) report["mpi"] = mpi_report;
    // What the run used: every option as resolved (defaults, then --config), and the up.
    report["settings"] = TextureConfigJson(config);
    report["config_file"] = a->config.empty() ? "" : fs::absolute(a->config).string();
    report["up"] = {prepared.up.x(), prepared.up.y(), prepared.up.z()};
    report["masked_photos"] = std::count_if(scene.views.begin(), scene.views.end(),
                                            [](const View& v) { return !v.mask_path.empty(); });
    WriteReport(out.path(), report);
    // Complete: move the products into OUT (replacing an older model's files).
    out.Commit();
    for (const auto& entry : fs::directory_iterator(a->out))
      if (entry.path().filename().string().rfind("model", 0) == 0 &&
          entry.path().filename() != ".model" && entry.is_regular_file())
        fs::remove(entry.path());
    for (const auto& entry : fs::directory_iterator(a->out / ".model"))
      fs::rename(entry.path(), a->out / entry.path().filename());
    fs::remove(a->out / ".model");
    fs::remove(a->out / "report.html");  // an earlier run's, now stale
    WriteOutputMarker(a->out);           // last: the folder now holds a complete result
    if (a->html_report) WriteHtmlReport(a->out);
    if (a->tiles) WriteTilesFolder(a->out / "tiles", model, geo, config.tiles);
    spdlog::info("textured {} of {} planes ({} photo decodes); model in {}", textured, todo.size(),
                 photo_decodes, (a->out / "model.glb").string());
  });
}

}  // namespace twintex::cli
