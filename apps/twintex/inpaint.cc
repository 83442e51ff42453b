// twintex inpaint: inpainting alone (§5.3), on one image and its mask.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "commands.h"
#include "twintex/core/error.h"
#include "twintex/inpaint/inpaint.h"
#include "twintex/io/image_io.h"

namespace twintex::cli {
namespace fs = std::filesystem;
namespace {

struct InpaintArgs {
  fs::path image, mask, out;
  std::string backend = "structure";
  std::string lines = "auto";
};

}  // namespace

void RegisterInpaint(CLI::App* app) {
  auto* cmd = app->add_subcommand("inpaint", "Fill the masked part of an image (paper §5.3)");
  auto a = std::make_shared<InpaintArgs>();
  cmd->add_option("--image", a->image, "Image to complete")->required();
  cmd->add_option("--mask", a->mask, "Mask: white = keep, black = fill (as the authors' release)")->required();
  cmd->add_option("--out", a->out, "Output image (PNG/JPEG/TIFF; written atomically)")->required();
  cmd->add_option("--backend", a->backend, "structure (default) | telea | shiftmap")
      ->check(CLI::IsMember({"structure", "telea", "shiftmap"}));
  cmd->add_option("--lines", a->lines,
                  "Principal line directions for structure: auto (detected), none, or a file of "
                  "segments 'x1 y1 x2 y2' per line");
  cmd->callback([a] {
    const cv::Mat image = ReadImage(a->image);
    const cv::Mat mask_image = cv::imread(a->mask.string(), cv::IMREAD_GRAYSCALE);
    if (mask_image.empty()) throw InputError(a->mask, "cannot read mask image");
    if (mask_image.size() != image.size())
      throw InputError(a->mask, fmt::format("mask is {}x{}, image {}x{}", mask_image.cols, mask_image.rows,
                                            image.cols, image.rows));
    const cv::Mat known = mask_image >= 128;
    if (cv::countNonZero(known) == 0) throw InputError(a->mask, "mask keeps nothing (all black)");
    const std::string ext = a->out.extension().string();
    if (!cv::haveImageWriter(a->out.string()))
      throw InputError(a->out, "unsupported output format '" + ext + "'");
    InpaintOptions options;
    options.backend = a->backend;
    std::vector<double> directions;
    if (a->backend == "structure") {
      if (a->lines == "auto") directions = DetectLineDirections(image, known);
      else if (a->lines != "none") directions = LineDirections(ReadLineFile(a->lines), image.size());
    }
    const InpaintResult r = Inpaint(image, known, options, directions);
    // Written beside the destination and renamed: no half-written output on failure.
    const fs::path tmp = a->out.parent_path() / ("." + a->out.stem().string() + ".tmp" + ext);
    if (!cv::imwrite(tmp.string(), r.image)) throw InputError(a->out, "cannot write image");
    fs::rename(tmp, a->out);
    const size_t hole = known.total() - static_cast<size_t>(cv::countNonZero(known));
    spdlog::info("{}: filled {} px ({:.1f} %) with {} in {:.2f} s{}", a->out.string(), hole,
                 100.0 * hole / known.total(), a->backend, r.seconds,
                 a->backend == "structure" ? fmt::format(" ({} candidate shifts, {} parts, directions {})",
                                                         r.structure.offsets.size(), r.structure.parts,
                                                         directions.size())
                                           : "");
  });
}

}  // namespace twintex::cli
