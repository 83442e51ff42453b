// ELSED against LSD on real facade photos (../shared/datasets/cmp-facade): milliseconds per
// megapixel, segments found and their length. Prints a table.
//   bench_lines [FOLDER] [MAX_IMAGES]
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "twintex/lines/line_detector.h"

namespace fs = std::filesystem;
using twintex::LineDetector;

int main(int argc, char** argv) {
  const fs::path folder =
      argc > 1 ? fs::path(argv[1]) : fs::path(TWINTEX_DATASETS) / "cmp-facade" / "base";
  const size_t max_images = argc > 2 ? std::stoul(argv[2]) : 60;
  std::vector<fs::path> files;
  if (fs::is_directory(folder))
    for (const auto& e : fs::directory_iterator(folder))
      if (e.path().extension() == ".jpg") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.size() > max_images) files.resize(max_images);
  if (files.empty()) {
    fmt::print(stderr, "bench_lines: no .jpg images in {}\n", folder.string());
    return 1;
  }
  std::vector<cv::Mat> images;
  double megapixels = 0;
  for (const fs::path& f : files) {
    cv::Mat g = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
    if (g.empty()) continue;
    megapixels += g.total() / 1e6;
    images.push_back(g);
  }
  fmt::print("{} facade images, {:.1f} megapixels, one thread\n", images.size(), megapixels);
  fmt::print("{:<8} {:>10} {:>14} {:>14} {:>16}\n", "detector", "ms/MP", "segments/MP",
             "mean length", "length >= 50 px");
  for (const auto& [name, det] :
       {std::pair{"elsed", LineDetector::kElsed}, {"lsd", LineDetector::kLsd}}) {
    size_t segments = 0, long_segments = 0;
    double length = 0, best = 1e30;
    for (int rep = 0; rep < 3; ++rep) {  // best of three passes
      segments = long_segments = 0;
      length = 0;
      const auto t0 = std::chrono::steady_clock::now();
      for (const cv::Mat& g : images)
        for (const auto& s : twintex::DetectSegments(g, det)) {
          ++segments;
          length += s.Length();
          long_segments += s.Length() >= 50;
        }
      best = std::min(
          best,
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    fmt::print("{:<8} {:>10.1f} {:>14.0f} {:>14.1f} {:>16.0f}\n", name, best / megapixels,
               segments / megapixels, segments ? length / segments : 0.0,
               long_segments / megapixels);
  }
  return 0;
}
