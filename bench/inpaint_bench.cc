// Inpainting benchmark (issue #6): known regions of real facades masked with realistic holes,
// filled by each backend, measured inside the hole against the truth. Prints a table.
//   bench_inpaint [--images N] [--backends structure,telea,shiftmap,mmrp,mmrp-plain] [--speed]
//                 [--mmrp-steps N --mmrp-jump J --mmrp-resamplings R --mmrp-model M] [EXTRA.png
//                 ...]
// mmrp-plain is the mmrp backend without MMNI (plain RePaint).
// cmp-facade images come from ../shared/datasets; EXTRA images are added as they are, and an
// EXTRA folder of `twintex texture --debug` pictures adds its two largest, almost fully observed,
// rectified plane textures (bench/inpaint.sh does this for castle-P19 and herz-jesu-P8).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "twintex/eval/inpaint_metrics.h"
#include "twintex/inpaint/inpaint.h"

namespace fs = std::filesystem;
using namespace twintex;

namespace {

// A ragged edge: a random walk of the boundary offset, smoothed.
std::vector<double> Ragged(int n, double base, double amplitude, std::mt19937& rng) {
  std::normal_distribution<double> step(0, amplitude / 6);
  std::vector<double> v(n);
  double x = 0;
  for (int i = 0; i < n; ++i) x = std::clamp(x + step(rng), -amplitude, amplitude), v[i] = base + x;
  return v;
}

// Hole masks (255 = hole) of the four kinds of the issue.
cv::Mat MakeHole(const std::string& kind, cv::Size size, std::mt19937& rng) {
  cv::Mat hole(size, CV_8UC1, cv::Scalar(0));
  std::uniform_real_distribution<double> u(0, 1);
  const int w = size.width, h = size.height;
  if (kind == "bottom") {  // cars, trees: a ragged strip along the bottom
    const auto top = Ragged(w, h * (0.75 + 0.1 * u(rng)), 0.08 * h, rng);
    for (int x = 0; x < w; ++x) hole(cv::Rect(x, int(top[x]), 1, h - int(top[x]))).setTo(255);
  } else if (kind == "side") {  // a strip along one side
    const bool left = u(rng) < 0.5;
    const auto edge = Ragged(h, w * (0.18 + 0.07 * u(rng)), 0.04 * w, rng);
    for (int y = 0; y < h; ++y) {
      const int e = std::clamp(int(edge[y]), 1, w - 1);
      hole(left ? cv::Rect(0, y, e, 1) : cv::Rect(w - e, y, e, 1)).setTo(255);
    }
  } else if (kind == "blobs") {  // 10-30 % of the area in ellipses
    const double target = 0.1 + 0.2 * u(rng);
    while (cv::countNonZero(hole) < target * w * h) {
      const cv::Point c(int(u(rng) * w), int(u(rng) * h));
      const cv::Size axes(int((0.03 + 0.07 * u(rng)) * w), int((0.03 + 0.07 * u(rng)) * h));
      cv::ellipse(hole, c, axes, 180 * u(rng), 0, 360, cv::Scalar(255), cv::FILLED);
    }
  } else {  // a rectangle of 20-30 % of the area
    const double area = 0.2 + 0.1 * u(rng), aspect = 0.6 + 0.8 * u(rng);
    const int rw = std::min(w - 2, int(std::sqrt(area * w * h * aspect))),
              rh = std::min(h - 2, int(area * w * h / rw));
    const int x = int(u(rng) * (w - rw)), y = int(u(rng) * (h - rh));
    hole(cv::Rect(x, y, rw, rh)).setTo(255);
  }
  return hole;
}

struct Sum {
  double psnr = 0, ssim = 0, structure = 0, sharpness = 0, seconds = 0;
  int n = 0, structure_n = 0;
  void Add(const InpaintMetrics& m, double s) {
    psnr += m.psnr, ssim += m.ssim, sharpness += m.sharpness, seconds += s, ++n;
    if (std::isfinite(m.structure)) structure += m.structure, ++structure_n;
  }
  std::string Row(const std::string& name) const {
    return fmt::format("{:<26} {:>5} {:>8.2f} {:>7.4f} {:>9.4f} {:>9.3f} {:>8.2f}", name, n,
                       psnr / n, ssim / n, structure_n ? structure / structure_n : NAN,
                       sharpness / n, seconds / n);
  }
};

InpaintOptions Options(const std::string& name, const StructureInpaintOptions& structure,
                       const MmrpOptions& mmrp) {
  InpaintOptions o;
  o.backend = ParseInpaintBackend(name == "mmrp-plain" ? "mmrp" : name);
  o.structure = structure;
  o.mmrp = mmrp;
  o.mmrp.mmni = name != "mmrp-plain";
  if (const std::string e = o.Check(); !e.empty()) throw std::runtime_error(e);
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  int images = 8;
  bool speed = false;
  fs::path dump;  // --dump DIR: every result image, with its figures on stderr
  std::vector<std::string> backends = {"structure", "telea", "shiftmap"};
  std::vector<fs::path> files;
  StructureInpaintOptions structure;  // --patch, --coherence, --coarse, --label-cycles ...: tuning
  MmrpOptions mmrp;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--images" && i + 1 < argc)
      images = std::stoi(argv[++i]);
    else if (a == "--patch" && i + 1 < argc)
      structure.patch = std::stoi(argv[++i]);
    else if (a == "--coherence" && i + 1 < argc)
      structure.coherence = std::stod(argv[++i]);
    else if (a == "--reach" && i + 1 < argc)
      structure.lattice_reach = std::stoi(argv[++i]);
    else if (a == "--coarse-search" && i + 1 < argc)
      structure.coarse_search = std::stod(argv[++i]);
    else if (a == "--coarse" && i + 1 < argc)
      structure.coarse_size = std::stoi(argv[++i]);
    else if (a == "--fine-iterations" && i + 1 < argc)
      structure.fine_iterations = std::stoi(argv[++i]);
    else if (a == "--coarse-iterations" && i + 1 < argc)
      structure.coarse_iterations = std::stoi(argv[++i]);
    else if (a == "--offsets" && i + 1 < argc)
      structure.offsets.count = std::stoi(argv[++i]);
    else if (a == "--label-cycles" && i + 1 < argc)
      structure.label_cycles = std::stoi(argv[++i]);
    else if (a == "--mmrp-steps" && i + 1 < argc)
      mmrp.steps = std::stoi(argv[++i]);
    else if (a == "--mmrp-jump" && i + 1 < argc)
      mmrp.jump_length = std::stoi(argv[++i]);
    else if (a == "--mmrp-resamplings" && i + 1 < argc)
      mmrp.resamplings = std::stoi(argv[++i]);
    else if (a == "--mmrp-model" && i + 1 < argc)
      mmrp.model = argv[++i];
    else if (a == "--speed")
      speed = true;
    else if (a == "--dump" && i + 1 < argc)
      dump = argv[++i];
    else if (a == "--backends" && i + 1 < argc) {
      backends.clear();
      std::stringstream s(argv[++i]);
      for (std::string b; std::getline(s, b, ',');) backends.push_back(b);
    } else if (fs::is_directory(a)) {
      // A `twintex texture --debug` folder: its two largest plane textures that photos observed
      // almost everywhere (the unobserved texels have no truth).
      std::vector<std::pair<double, fs::path>> planes;
      for (const auto& e : fs::directory_iterator(a)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("plane_", 0) != 0 || name.find("_texture.png") == std::string::npos)
          continue;
        const cv::Mat t = cv::imread(e.path().string(), cv::IMREAD_GRAYSCALE);
        if (t.empty() || std::min(t.cols, t.rows) < 128) continue;
        if (cv::countNonZero(t) >= 0.97 * t.total())
          planes.push_back({double(t.total()), e.path()});
      }
      std::sort(planes.rbegin(), planes.rend());
      for (size_t k = 0; k < planes.size() && k < 2; ++k) files.push_back(planes[k].second);
    } else {
      files.emplace_back(a);
    }
  }
  std::vector<fs::path> cmp;
  for (const auto& e : fs::directory_iterator(fs::path(TWINTEX_DATASETS) / "cmp-facade" / "base"))
    if (e.path().extension() == ".jpg") cmp.push_back(e.path());
  std::sort(cmp.begin(), cmp.end());
  // Every (N/images)-th image, for variety.
  std::vector<fs::path> chosen;
  for (int k = 0; k < images && !cmp.empty(); ++k) chosen.push_back(cmp[(k * cmp.size()) / images]);
  chosen.insert(chosen.end(), files.begin(), files.end());

  fmt::print("{:<26} {:>5} {:>8} {:>7} {:>9} {:>9} {:>8}\n", "backend / mask", "cases", "PSNR",
             "SSIM", "structure", "sharpness", "seconds");
  std::map<std::string, Sum> by_backend;
  std::map<std::string, std::map<std::string, Sum>> by_kind;
  const std::vector<std::string> kinds = {"bottom", "blobs", "side", "rectangle"};
  for (size_t f = 0; f < chosen.size(); ++f) {
    const cv::Mat truth = cv::imread(chosen[f].string(), cv::IMREAD_COLOR);
    if (truth.empty()) {
      fmt::print(stderr, "{}: cannot read image\n", chosen[f].string());
      return 1;
    }
    for (size_t k = 0; k < kinds.size(); ++k) {
      std::mt19937 rng(static_cast<unsigned>(1000 * f + k + 1));
      const cv::Mat hole = MakeHole(kinds[k], truth.size(), rng);
      const cv::Mat known = hole == 0;
      const std::vector<double> directions = DetectLineDirections(truth, known);
      for (const std::string& b : backends) {
        const InpaintOptions o = Options(b, structure, mmrp);
        const auto start = std::chrono::steady_clock::now();
        const InpaintResult r =
            Inpaint(truth, known, o, o.UsesLineDirections() ? directions : std::vector<double>{});
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const InpaintMetrics m = MeasureInpainting(r.image, truth, hole);
        by_backend[b].Add(m, s);
        if (!dump.empty()) {
          fs::create_directories(dump);
          const std::string stem = fmt::format("{}/{:02d}_{}_{}", dump.string(), f, kinds[k], b);
          cv::imwrite(stem + ".jpg", r.image);
          fmt::print(stderr, "{} structure {:.3f} PSNR {:.2f}\n", stem, m.structure, m.psnr);
        }
        by_kind[b][kinds[k]].Add(m, s);
      }
    }
    fmt::print(stderr, "{}/{} {}\n", f + 1, chosen.size(), chosen[f].filename().string());
  }
  for (const std::string& b : backends) {
    for (const std::string& k : kinds) fmt::print("{}\n", by_kind[b][k].Row(b + " / " + k));
    fmt::print("{}\n", by_backend[b].Row(b + " / all"));
  }
  if (speed) {
    // The speed goal: a 30 % hole in a 2048 x 2048 facade.
    cv::Mat big;
    cv::resize(cv::imread(chosen[0].string(), cv::IMREAD_COLOR), big, cv::Size(2048, 2048), 0, 0,
               cv::INTER_CUBIC);
    cv::Mat hole(big.size(), CV_8UC1, cv::Scalar(0));
    hole(cv::Rect(512, 600, 1122, 1122)).setTo(255);  // 30.0 % of the area
    const std::vector<double> directions = DetectLineDirections(big, hole == 0);
    for (const std::string& b : backends) {
      if (b == "telea" || b == "shiftmap") continue;
      const auto start = std::chrono::steady_clock::now();
      const InpaintResult r = Inpaint(big, hole == 0, Options(b, structure, mmrp), directions);
      const double s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      fmt::print("speed: {}, 2048x2048, hole {:.1f} %: {:.2f} s (line detection included: no)\n", b,
                 100.0 * cv::countNonZero(hole) / hole.total(), s);
    }
  }
  return 0;
}
