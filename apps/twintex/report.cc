// twintex report OUT: OUT/report.html from a finished texture run (html_report).
#include <spdlog/spdlog.h>

#include "commands.h"
#include "twintex/pipeline/html_report.h"

namespace twintex::cli {

void RegisterReport(CLI::App* app) {
  auto* cmd = app->add_subcommand(
      "report",
      "Write OUT/report.html (self-contained) from a texture run's report.json and, "
      "with texture --debug, its pictures");
  struct Args {
    std::filesystem::path out;
    HtmlReportOptions options;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("OUT", a->out, "The output folder of twintex texture")->required();
  cmd->add_option("--picture-side", a->options.picture_side,
                  "Longest side of an embedded picture, px (0: from the number of pictures, so "
                  "that the page stays near 24 MB)");
  cmd->add_option("--eval", a->options.eval_dir,
                  "twintex eval's output folder (metrics.json, and renders/ from its --renders): "
                  "the held-out views' section. Default: OUT/eval when it is there");
  cmd->callback([a] {
    const HtmlReportSummary s = WriteHtmlReport(a->out, a->options);
    spdlog::info("{}: {} planes, {} pictures, {:.1f} MB", (a->out / "report.html").string(),
                 s.planes, s.pictures, s.bytes / 1e6);
  });
}

}  // namespace twintex::cli
