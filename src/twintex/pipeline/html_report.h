// The run's report as one self-contained HTML page (OUT/report.html): the summary of
// report.json (inputs, settings, timings as a chart, memory, photo decodes) and, per plane in
// pipeline order, the pictures `texture --debug` wrote (candidates' coverage, the selection
// order as the paper's Fig. 7, the levels of lines and the adaptive mesh before and after the
// warp per stitched photo, what the occluder check removed, the final texture) with the plane's
// figures and every fallback with its reason; with twintex eval's results in OUT/eval/, the
// held-out views' figures and photo | render | difference pictures. Pictures are embedded (JPEG,
// reduced), so the file reads offline and alone.
#pragma once

#include <filesystem>
#include <string>

namespace twintex {

struct HtmlReportOptions {
  // Longest side of an embedded picture, px; 0: chosen from the number of pictures so that the
  // page stays near 24 MB (a 150-plane model included), 160 to 640 px.
  int picture_side = 0;
  int jpeg_quality = 80;
  // twintex eval's output (metrics.json, renders/ from --renders); empty: OUT/eval. Optional.
  std::filesystem::path eval_dir;
  std::string Check() const;
};

struct HtmlReportSummary {
  size_t planes = 0, pictures = 0, bytes = 0;
};

// Writes OUT/report.html from OUT/report.json and OUT/debug/ (pictures are optional: without
// --debug the page has the figures only). Written whole or not at all; InputError naming the
// file when report.json is missing or not a twintex report.
HtmlReportSummary WriteHtmlReport(const std::filesystem::path& out,
                                  const HtmlReportOptions& options = {});

}  // namespace twintex
