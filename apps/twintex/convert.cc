// twintex convert: calibration from one format to another.
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "twintex/core/progress.h"
#include "twintex/io/camera_files_io.h"
#include "twintex/io/colmap_io.h"
#include "twintex/io/file_util.h"
#include "twintex/io/image_io.h"
#include "twintex/scene/undistort.h"

namespace twintex::cli {
namespace fs = std::filesystem;
namespace {

struct ConvertArgs {
  SceneArgs scene;
  std::string to;
  fs::path out;
  bool overwrite = false;
  int jpeg_quality = 98;
};

// .cam files named after the image stems. Cameras .cam cannot describe (fisheye, tangential,
// ...) get undistorted images written beside their pinhole .cam, as MVE's makescene does.
void WriteCams(const Scene& scene, const fs::path& dir, int jpeg_quality) {
  std::vector<size_t> to_undistort;
  for (size_t i = 0; i < scene.views.size(); ++i) {
    const View& v = scene.views[i];
    const Camera& cam = scene.CameraOf(v);
    const fs::path file = dir / (fs::path(v.name).stem().string() + ".cam");
    if (fs::exists(file))
      throw InputError(file, "two images share this stem; .cam names would clash");
    if (RepresentableAsCam(cam)) {
      WriteCamFile(file, cam, v.R, scene.WorldTranslation(v));
    } else {
      WriteCamFile(file, cam.UndistortedPinhole(), v.R, scene.WorldTranslation(v));
      to_undistort.push_back(i);
    }
  }
  if (to_undistort.empty()) return;
  spdlog::info("{} of {} cameras have distortion .cam cannot express: writing undistorted images",
               to_undistort.size(), scene.views.size());
  Progress progress("undistort", to_undistort.size(), "images");
  tbb::parallel_for(size_t(0), to_undistort.size(), [&](size_t k) {
    const View& v = scene.views[to_undistort[k]];
    const cv::Mat img = UndistortImage(ReadImage(v.image_path), scene.CameraOf(v));
    const fs::path file = dir / (fs::path(v.name).stem().string() + ".jpg");
    if (!cv::imwrite(file.string(), img, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality}))
      throw InputError(file, "cannot write image");
    progress.Step();
  });
}

}  // namespace

void RegisterConvert(CLI::App* app) {
  auto* cmd = app->add_subcommand("convert", "Convert a calibration to another format");
  auto a = std::make_shared<ConvertArgs>();
  a->scene.Add(cmd, /*mesh_option=*/false);
  cmd->add_option("--to", a->to, "Target format")
      ->required()
      ->check(CLI::IsMember({"colmap-text", "colmap-bin", "cam"}));
  cmd->add_option("--out", a->out, "Output folder (created; written atomically)")->required();
  cmd->add_flag("--overwrite", a->overwrite, "Replace an existing output folder");
  cmd->add_option("--jpeg-quality", a->jpeg_quality, "Quality of undistorted images (cam target)")
      ->check(CLI::Range(50, 100));
  cmd->callback([a] {
    const SceneInput input = a->scene.Resolve();
    CheckOutputLocation(a->out, a->scene.InputPaths(input));
    const Scene scene = LoadScene(input);
    StagedOutputDir out(a->out, a->overwrite);
    if (a->to == "colmap-text")
      WriteColmapText(scene, out.path());
    else if (a->to == "colmap-bin")
      WriteColmapBinary(scene, out.path());
    else
      WriteCams(scene, out.path(), a->jpeg_quality);
    out.Commit();
    spdlog::info("wrote {} cameras as {} to {}", scene.views.size(), a->to, a->out.string());
  });
}

}  // namespace twintex::cli
