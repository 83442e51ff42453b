// twintex synth: scenes with ground truth, made without any download.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands.h"
#include "twintex/io/file_util.h"
#include "twintex/synth/demo_scene.h"
#include "twintex/synth/synth_scene.h"

namespace twintex::cli {
namespace fs = std::filesystem;
namespace {

std::pair<double, double> ParsePair(const std::string& s, const char* option) {
  double a, b;
  char tail;
  if (std::sscanf(s.c_str(), "%lf,%lf%c", &a, &b, &tail) != 2)
    throw InputError(option, fmt::format("expected two numbers A,B, got '{}'", s));
  return {a, b};
}

}  // namespace

void RegisterSynth(CLI::App* app) {
  auto* cmd = app->add_subcommand("synth", "Generate a synthetic scene with ground truth");
  struct Args {
    std::string preset = "building", size, pose_noise, proxy_error, capture = "mixed",
                model = "PINHOLE";
    uint32_t seed = 1;
    int views = 0, buildings = 0, supersampling = 0;
    double focal_noise = 0, texel = 0;
    bool no_occluders = false, overwrite = false;
    std::vector<double> distortion, offset;
    fs::path out;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--preset", a->preset,
                  "facade: one wall, 12 views 1600x1200; building: one building with ~20 planes, "
                  "40 views 2000x1500; block: 8 buildings, 150 views 3000x2000; box: the minimal "
                  "scene of `make demo` (no photometric effects)")
      ->check(CLI::IsMember({"facade", "building", "block", "box"}));
  cmd->add_option("--seed", a->seed, "Random seed (same seed, same bytes)");
  cmd->add_option("--out", a->out, "Output folder (written atomically)")->required();
  cmd->add_option("--image-size", a->size, "WxH (default: the preset's)");
  cmd->add_option("--views", a->views, "Number of photos (default: the preset's)");
  cmd->add_option("--pose-noise", a->pose_noise,
                  "DEG,DIST: std of the written calibration's rotation (degrees) and centre "
                  "(scene units) error; the photos are rendered with the true poses");
  cmd->add_option("--proxy-error", a->proxy_error,
                  "SIGMA[,TILT_DEG]: the written proxy departs from the true geometry as a "
                  "modelled one does: each plane but the ground moved along its normal (std SIGMA "
                  "metres) and tilted (std TILT_DEG, default 1 degree); the photos stay exact");
  cmd->add_option("--capture", a->capture,
                  "mixed: the preset's camera placement; ground: every photo from 1.5-2 m above "
                  "the ground (building and block presets)")
      ->check(CLI::IsMember({"mixed", "ground"}));
  cmd->add_option("--focal-noise", a->focal_noise, "Relative std of the written focal length");
  cmd->add_flag("--no-occluders", a->no_occluders, "No trees, cars or lamp posts");
  cmd->add_option("--buildings", a->buildings, "Buildings in the block preset (default 8)");
  cmd->add_option("--texel", a->texel, "Metres per texel of the true facades and gt/ planes");
  cmd->add_option("--supersampling", a->supersampling, "NxN samples per pixel (default 2)");
  cmd->add_option("--camera-model", a->model, "box preset: COLMAP camera model of the photos");
  cmd->add_option("--distortion", a->distortion, "box preset: distortion parameters")
      ->delimiter(',');
  cmd->add_option("--world-offset", a->offset, "box preset: x,y,z added to all coordinates")
      ->delimiter(',')
      ->expected(3);
  cmd->add_flag("--overwrite", a->overwrite, "Replace an existing output folder");
  cmd->callback([a] {
    int width = 0, height = 0;
    if (!a->size.empty() && std::sscanf(a->size.c_str(), "%dx%d", &width, &height) != 2)
      throw InputError("--image-size", fmt::format("expected WxH, got '{}'", a->size));
    StagedOutputDir out(a->out, a->overwrite);
    if (a->preset == "box") {
      DemoSceneOptions o;
      o.seed = a->seed;
      if (width) o.width = width, o.height = height;
      if (a->views) o.num_views = a->views;
      const auto model = CameraModelFromName(a->model);
      if (!model) throw InputError("--camera-model", fmt::format("unknown model '{}'", a->model));
      o.camera_model = *model;
      o.distortion = a->distortion;
      if (a->offset.size() == 3) o.world_offset = {a->offset[0], a->offset[1], a->offset[2]};
      const std::string problem = o.Check();
      if (!problem.empty()) throw InputError("synth", problem);
      WriteDemoScene(o, out.path());
    } else {
      synth::SynthOptions o = synth::SynthOptions::ForPreset(a->preset);
      o.seed = a->seed;
      if (width) o.width = width, o.height = height;
      if (a->views) o.views = a->views;
      if (a->buildings) o.buildings = a->buildings;
      if (a->texel > 0) o.facade_texel = a->texel;
      if (a->supersampling) o.supersampling = a->supersampling;
      if (!a->pose_noise.empty())
        std::tie(o.pose_noise_deg, o.pose_noise_dist) = ParsePair(a->pose_noise, "--pose-noise");
      o.focal_noise = a->focal_noise;
      o.capture = a->capture;
      if (!a->proxy_error.empty()) {
        if (a->proxy_error.find(',') == std::string::npos) a->proxy_error += ",1";
        std::tie(o.proxy_error, o.proxy_tilt_deg) = ParsePair(a->proxy_error, "--proxy-error");
      }
      o.occluders = !a->no_occluders;
      const std::string problem = o.Check();
      if (!problem.empty()) throw InputError("synth", problem);
      synth::WriteSynthScene(o, out.path());
    }
    out.Commit();
    spdlog::info("wrote synthetic scene '{}' to {}", a->preset, a->out.string());
  });
}

}  // namespace twintex::cli
