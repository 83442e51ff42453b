#include "twintex/inpaint/inpaint.h"

#include <chrono>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <opencv2/xphoto/inpainting.hpp>
#include <sstream>
#include <stdexcept>

#include "twintex/core/error.h"
#include "twintex/io/file_util.h"
#include "twintex/lines/levels_of_lines.h"
#include "twintex/lines/line_detector.h"

namespace twintex {

InpaintBackend ParseInpaintBackend(const std::string& name) {
  if (name == "structure") return InpaintBackend::kStructure;
  if (name == "mmrp") return InpaintBackend::kMmrp;
  if (name == "telea") return InpaintBackend::kTelea;
  if (name == "shiftmap") return InpaintBackend::kShiftmap;
  throw std::invalid_argument("unknown inpainting backend '" + name +
                              "' (structure, mmrp, telea, shiftmap)");
}

std::string ToString(InpaintBackend b) {
  switch (b) {
    case InpaintBackend::kStructure:
      return "structure";
    case InpaintBackend::kMmrp:
      return "mmrp";
    case InpaintBackend::kTelea:
      return "telea";
    case InpaintBackend::kShiftmap:
      return "shiftmap";
  }
  return "?";
}

std::string InpaintOptions::Check() const {
  if (backend == InpaintBackend::kMmrp) {
    if (!MmrpAvailable()) return "inpaint.backend: mmrp " + MmrpUnavailableReason();
    if (std::string e = mmrp.Check(); !e.empty()) return e;
  }
  if (!(telea_radius > 0)) return "inpaint.telea_radius must be positive";
  if (structure.patch < 3 || structure.patch % 2 == 0) return "inpaint.patch must be odd and >= 3";
  if (structure.coarse_size < 32) return "inpaint.coarse_size must be >= 32";
  return {};
}

std::vector<double> LineDirections(const LineSet& lines, const cv::Size& size) {
  const LineOptions lo;
  const double s = lo.Scale(size);
  const LineSet merged =
      MergeLines(lines, lo.merge_cos, std::max(1.5, lo.merge_distance * s),
                 std::max(1.5, lo.merge_gap * s), std::max(1.5, lo.cluster_min_length * s));
  const auto clusters = ClusterLines(merged, size, std::max(1.5, lo.cluster_min_length * s),
                                     lo.max_center_distance, lo.max_radius);
  std::vector<double> angles, weights;
  for (const LineCluster& c : clusters) {
    double w = 0;
    for (int m : c.members) w += merged[m].Length();
    angles.push_back(c.angle), weights.push_back(w);
  }
  return PrincipalDirections(angles, weights);
}

std::vector<double> DetectLineDirections(const cv::Mat& image, const cv::Mat& known) {
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  cv::Mat inner;
  cv::erode(known != 0, inner, cv::Mat(), cv::Point(-1, -1), 2);
  auto in = [&](const Eigen::Vector2d& p) {
    const int x = int(p.x()), y = int(p.y());
    return x >= 0 && y >= 0 && x < inner.cols && y < inner.rows && inner.at<uchar>(y, x);
  };
  LineSet kept;
  for (const LineSegment& l : DetectSegments(gray, LineDetector::kElsed))
    if (in(l.a) && in(l.b)) kept.push_back(l);
  return LineDirections(kept, image.size());
}

LineSet ReadLineFile(const std::string& path) {
  const std::string text = ReadFileBytes(path, /*allow_empty=*/true);
  LineSet lines;
  size_t pos = 0;
  for (int n = 1; pos < text.size(); ++n) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    std::string_view row = std::string_view(text).substr(pos, eol - pos);
    pos = eol + 1;
    if (const size_t hash = row.find('#'); hash != std::string_view::npos)
      row = row.substr(0, hash);
    const auto tok = SplitWhitespace(row);
    if (tok.empty()) continue;
    double v[4];
    bool ok = tok.size() == 4;
    for (size_t i = 0; ok && i < 4; ++i) ok = ParseDouble(tok[i], &v[i]) && std::isfinite(v[i]);
    if (!ok)
      throw InputError(path, "line " + std::to_string(n) +
                                 ": expected four finite numbers x1 y1 x2 y2, got '" +
                                 std::string(row) + "'");
    lines.push_back({{v[0], v[1]}, {v[2], v[3]}});
  }
  return lines;
}

InpaintResult Inpaint(const cv::Mat& image, const cv::Mat& known_in, const InpaintOptions& o,
                      const std::vector<double>& directions, const cv::Mat& fill) {
  CV_Assert(image.type() == CV_8UC3 && known_in.type() == CV_8UC1 &&
            known_in.size() == image.size());
  const auto start = std::chrono::steady_clock::now();
  const cv::Mat known = BinaryMask(known_in);
  const cv::Mat hole = HoleMask(known, fill);
  InpaintResult r;
  if (cv::countNonZero(hole) == 0 || cv::countNonZero(known) == 0) {
    r.image = image.clone();  // nothing to fill, or nothing to fill from
  } else {
    switch (o.backend) {
      case InpaintBackend::kStructure:
        r.image = InpaintStructure(image, known, directions, o.structure, &r.structure, hole);
        break;
      case InpaintBackend::kMmrp:
        r.image = InpaintMmrp(image, known, hole, directions, o.mmrp, &r.mmrp);
        break;
      case InpaintBackend::kTelea:
        // Everything unknown is filled (so that texels outside `fill` do not act as sources).
        cv::inpaint(image, known == 0, r.image, o.telea_radius, cv::INPAINT_TELEA);
        break;
      case InpaintBackend::kShiftmap: {
        // xphoto expects a CIELab-like colour space; mask non-zero = valid, as ours.
        cv::Mat lab, filled;
        cv::cvtColor(image, lab, cv::COLOR_BGR2Lab);
        cv::xphoto::inpaint(lab, known, filled, cv::xphoto::INPAINT_SHIFTMAP);
        cv::cvtColor(filled, r.image, cv::COLOR_Lab2BGR);
        break;
      }
    }
    image.copyTo(r.image, hole == 0);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace twintex
