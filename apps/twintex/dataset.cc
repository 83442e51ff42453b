// twintex dataset: a TwinTexSet-style training set for MMRP (paper §5.3) from scenes we read.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands.h"
#include "twintex/core/error.h"
#include "twintex/core/progress.h"
#include "twintex/io/file_util.h"
#include "twintex/pipeline/facade_dataset.h"
#include "twintex/scene/scene_loader.h"

namespace twintex::cli {
namespace fs = std::filesystem;
namespace {

struct DatasetArgs {
  std::vector<fs::path> scenes;
  fs::path out;
  FacadeDatasetOptions options;
  bool keep_holdout = false, overwrite = false;
};

}  // namespace

void RegisterDataset(CLI::App* app) {
  auto* cmd = app->add_subcommand(
      "dataset", "Facade crops for training the MMRP inpainting model (paper §5.3)");
  auto a = std::make_shared<DatasetArgs>();
  cmd->add_option("--scene", a->scenes, "Scene folder (repeat for more scenes)")->required();
  cmd->add_option("--out", a->out, "Output folder: crops per scene and manifest.json")->required();
  cmd->add_option("--size", a->options.size, "Crop side in texels (default 512)");
  cmd->add_option("--min-sharpness", a->options.min_sharpness,
                  "Drop crops whose Laplacian variance is below this (default 30)");
  cmd->add_option("--max-vegetation", a->options.max_vegetation,
                  "Drop crops with more vegetation-like texels than this share (default 0.3)");
  cmd->add_option("--max-sky", a->options.max_sky,
                  "Drop crops with more sky-like texels than this share (default 0.3)");
  cmd->add_option("--max-angle", a->options.max_angle_deg,
                  "Drop crops seen further than this from the plane's normal, degrees (60)");
  cmd->add_flag("--keep-holdout", a->keep_holdout,
                "Use the photos of a scene's holdout.txt too (left out by default)");
  cmd->add_flag("--overwrite", a->overwrite, "Replace an existing output folder");
  cmd->callback([a] {
    if (const std::string e = a->options.Check(); !e.empty()) throw CLI::ValidationError(e);
    std::vector<FacadeSceneInput> scenes;
    std::vector<fs::path> inputs = a->scenes;
    for (const fs::path& dir : a->scenes) {
      FacadeSceneInput s;
      s.input = ResolveSceneFolder(dir);
      fs::path normal = fs::absolute(dir).lexically_normal();
      if (normal.filename().empty()) normal = normal.parent_path();  // a trailing slash
      s.name = normal.filename().string();
      for (const FacadeSceneInput& other : scenes)
        if (other.name == s.name)
          throw InputError(dir, "two scenes named '" + s.name + "' (their crops would mix)");
      if (!a->keep_holdout && fs::is_regular_file(dir / "holdout.txt")) {
        const std::set<std::string> names = ReadViewList(dir / "holdout.txt");
        s.excluded_views.assign(names.begin(), names.end());
      }
      scenes.push_back(std::move(s));
    }
    CheckOutputLocation(a->out, inputs);
    StagedOutputDir out(a->out, a->overwrite);
    std::unique_ptr<Progress> progress;
    size_t progress_scene = scenes.size();
    const nlohmann::json manifest = BuildFacadeDataset(
        scenes, out.path(), a->options, [&](size_t scene, size_t done, size_t total) {
          if (scene != progress_scene) {
            progress = std::make_unique<Progress>(
                fmt::format("dataset: {} planes", scenes[scene].name), total);
            progress_scene = scene;
          }
          progress->Reach(done);
        });
    WriteFileAtomically(out.path() / "manifest.json", manifest.dump(1));
    out.Commit();
    spdlog::info("{}: {} crops of {} px from {} scenes (dropped: {})", a->out.string(),
                 manifest["crops"].size(), a->options.size, scenes.size(),
                 manifest["dropped"].dump());
  });
}

}  // namespace twintex::cli
