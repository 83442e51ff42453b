// twintex synth: scenes with ground truth, made without any download.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands.h"
#include "twintex/io/file_util.h"
#include "twintex/synth/demo_scene.h"

namespace twintex::cli {
namespace fs = std::filesystem;

void RegisterSynth(CLI::App* app) {
  auto* cmd = app->add_subcommand("synth", "Generate a synthetic scene with ground truth");
  struct Args {
    std::string preset = "box", size, model = "PINHOLE";
    std::vector<double> distortion, offset;
    fs::path out;
    bool overwrite = false;
    DemoSceneOptions options;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--preset", a->preset,
                  "Scene preset. box: one building on a ground plane (the built-in demo scene)")
      ->check(CLI::IsMember({"box"}));
  cmd->add_option("--seed", a->options.seed, "Random seed (same seed, same bytes)");
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->add_option("--image-size", a->size, "WxH (default 640x480)");
  cmd->add_option("--views", a->options.num_views, "Number of photos");
  cmd->add_option("--camera-model", a->model, "COLMAP camera model of the photos");
  cmd->add_option("--distortion", a->distortion, "Distortion parameters of that model")
      ->delimiter(',');
  cmd->add_option("--world-offset", a->offset, "x,y,z added to all coordinates (e.g. UTM)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_flag("--overwrite", a->overwrite, "Replace an existing output folder");
  cmd->callback([a] {
    DemoSceneOptions o = a->options;
    if (!a->size.empty() && std::sscanf(a->size.c_str(), "%dx%d", &o.width, &o.height) != 2)
      throw InputError("--image-size", fmt::format("expected WxH, got '{}'", a->size));
    const auto model = CameraModelFromName(a->model);
    if (!model) throw InputError("--camera-model", fmt::format("unknown model '{}'", a->model));
    o.camera_model = *model;
    o.distortion = a->distortion;
    if (a->offset.size() == 3) o.world_offset = {a->offset[0], a->offset[1], a->offset[2]};
    const std::string problem = o.Check();
    if (!problem.empty()) throw InputError("synth", problem);
    StagedOutputDir out(a->out, a->overwrite);
    WriteDemoScene(o, out.path());
    out.Commit();
    spdlog::info("wrote synthetic scene '{}' ({} views, {}x{}) to {}", a->preset, o.num_views,
                 o.width, o.height, a->out.string());
  });
}

}  // namespace twintex::cli
