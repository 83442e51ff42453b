// twintex inpaint: inpainting alone (§5.3), on one image and its mask.
#include "twintex/inpaint/inpaint.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "commands.h"
#include "twintex/core/error.h"
#include "twintex/io/file_util.h"
#include "twintex/io/image_io.h"

namespace twintex::cli {
namespace fs = std::filesystem;
namespace {

struct InpaintArgs {
  fs::path image, mask, out;
  std::string backend = "structure";
  std::string lines = "auto";
  MmrpOptions mmrp;
  bool plain_repaint = false, large_variance = false;
};

}  // namespace

void RegisterInpaint(CLI::App* app) {
  auto* cmd = app->add_subcommand("inpaint", "Fill the masked part of an image (paper §5.3)");
  auto a = std::make_shared<InpaintArgs>();
  cmd->add_option("--image", a->image, "Image to complete")->required();
  cmd->add_option("--mask", a->mask, "Mask: white = keep, black = fill (as the authors' release)")
      ->required();
  cmd->add_option("--out", a->out, "Output image (PNG/JPEG/TIFF; written atomically)")->required();
  cmd->add_option("--backend", a->backend, "structure (default) | mmrp | telea | shiftmap")
      ->check(CLI::IsMember({"structure", "mmrp", "telea", "shiftmap"}));
  cmd->add_option("--model", a->mmrp.model,
                  "mmrp: TorchScript model (default: $TWINTEX_MMRP_MODEL, else the shipped one)");
  cmd->add_option("--steps", a->mmrp.steps, "mmrp: respaced diffusion steps (default 250)");
  cmd->add_option("--jump-length", a->mmrp.jump_length, "mmrp: RePaint jump length (default 10)");
  cmd->add_option("--resamplings", a->mmrp.resamplings,
                  "mmrp: RePaint resamplings per jump (default 10; 1: none)");
  cmd->add_option("--seed", a->mmrp.seed, "mmrp: random seed (default 1)");
  cmd->add_flag("--no-mmni", a->plain_repaint, "mmrp: plain RePaint, without MMNI");
  cmd->add_flag("--large-variance", a->large_variance,
                "mmrp: sample a fixed-variance model with beta_t (guided-diffusion's default) "
                "instead of the posterior variance");
  cmd->add_option("--lines", a->lines,
                  "Principal line directions for structure: auto (detected), none, or a file of "
                  "segments 'x1 y1 x2 y2' per line");
  cmd->callback([a] {
    const fs::path line_file =
        a->lines == "auto" || a->lines == "none" ? fs::path() : fs::path(a->lines);
    CheckOutputLocation(a->out, std::vector<fs::path>{a->image, a->mask, line_file});
    const cv::Mat image = ReadImage(a->image);
    const cv::Mat mask_image = ReadGrayImage(a->mask);
    if (mask_image.size() != image.size())
      throw InputError(a->mask, fmt::format("mask is {}x{}, image {}x{}", mask_image.cols,
                                            mask_image.rows, image.cols, image.rows));
    const cv::Mat known = mask_image >= 128;
    if (cv::countNonZero(known) == 0) throw InputError(a->mask, "mask keeps nothing (all black)");
    const std::string ext = a->out.extension().string();
    if (!cv::haveImageWriter(a->out.string()))
      throw InputError(a->out, "unsupported output format '" + ext + "'");
    InpaintOptions options;
    options.backend = ParseInpaintBackend(a->backend);
    options.mmrp = a->mmrp;
    options.mmrp.mmni = !a->plain_repaint;
    options.mmrp.fixed_small_variance = !a->large_variance;
    if (const std::string e = options.Check(); !e.empty()) throw CLI::ValidationError(e);
    std::vector<double> directions;
    if (options.UsesLineDirections()) {
      if (a->lines == "auto")
        directions = DetectLineDirections(image, known);
      else if (a->lines != "none")
        directions = LineDirections(ReadLineFile(a->lines), image.size());
    }
    const InpaintResult r = Inpaint(image, known, options, directions);
    // Written beside the destination and renamed: no half-written output on failure.
    std::vector<uchar> encoded;
    if (!cv::imencode(ext, r.image, encoded)) throw InputError(a->out, "cannot encode image");
    WriteFileAtomically(
        a->out, std::string_view(reinterpret_cast<const char*>(encoded.data()), encoded.size()));
    const size_t hole = known.total() - static_cast<size_t>(cv::countNonZero(known));
    spdlog::info("{}: filled {} px ({:.1f} %) with {} in {:.2f} s{}", a->out.string(), hole,
                 100.0 * hole / known.total(), a->backend, r.seconds,
                 a->backend == "structure"
                     ? fmt::format(" ({} candidate shifts, {} parts, directions {})",
                                   r.structure.offsets.size(), r.structure.parts, directions.size())
                 : a->backend == "mmrp"
                     ? fmt::format(" ({} windows, {} model evaluations, downscale {:.1f})",
                                   r.mmrp.windows, r.mmrp.model_evaluations, r.mmrp.max_downscale)
                     : "");
  });
}

}  // namespace twintex::cli
