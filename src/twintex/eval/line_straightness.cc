#include "twintex/eval/line_straightness.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "twintex/core/subpixel.h"
#include "twintex/lines/levels_of_lines.h"
#include "twintex/lines/line_detector.h"

namespace twintex {

std::vector<cv::Mat> AtlasUseMasks(const TexturedModel& model) {
  std::vector<cv::Mat> masks;
  for (const cv::Mat& a : model.atlases) masks.emplace_back(a.size(), CV_8UC1, cv::Scalar(0));
  const PolygonMesh& m = model.mesh;
  if (!m.HasTexcoords()) return masks;
  for (size_t f = 0; f < m.NumFaces(); ++f) {
    const int32_t material = m.face_material.empty() ? -1 : m.face_material[f];
    if (material < 0 || material >= static_cast<int32_t>(masks.size())) continue;
    cv::Mat& mask = masks[material];
    std::vector<cv::Point> poly;
    for (uint32_t t : m.FaceTexcoords(f))  // OBJ convention: v up
      poly.emplace_back(int(std::lround(m.texcoords[t].x() * mask.cols - 0.5)),
                        int(std::lround((1 - m.texcoords[t].y()) * mask.rows - 0.5)));
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255));
  }
  return masks;
}

namespace {
// Canny edges of a smoothed grey image with its gradients; `use` (may be empty) limits where
// edge pixels count.
struct EdgeField {
  cv::Mat edges, gx, gy, magnitude, use;
};
cv::Mat Gray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

// `gray`: 8-bit, one channel.
EdgeField MakeEdgeField(const cv::Mat& gray, const cv::Mat& use) {
  cv::Mat smooth;
  EdgeField f;
  f.use = use;
  cv::GaussianBlur(gray, smooth, cv::Size(5, 5), 1.0);
  cv::Canny(smooth, f.edges, 30, 90);
  cv::Sobel(smooth, f.gx, CV_32F, 1, 0);
  cv::Sobel(smooth, f.gy, CV_32F, 0, 1);
  cv::magnitude(f.gx, f.gy, f.magnitude);
  return f;
}

struct EdgePoint {
  Eigen::Vector2d p;  // sub-pixel position
  double along;       // distance from the line's start, along it
  double offset;      // signed distance from the line, along its normal
  int sign;           // polarity: the gradient along or against the normal
};

// The edge pixels within `band` px of `l` (and between its ends) whose gradient is within 20
// degrees of its normal. Sub-pixel: each is moved across the edge to the parabola peak of the
// gradient magnitude (along the axis nearer the normal).
std::vector<EdgePoint> EdgePointsNear(const EdgeField& f, const LineSegment& l, double band) {
  const Eigen::Vector2d dir = (l.b - l.a).normalized(), normal(-dir.y(), dir.x());
  const double length = l.Length(), cos20 = std::cos(20 * M_PI / 180);
  const int pad = int(std::ceil(band)) + 2;
  const cv::Rect box = cv::Rect(cv::Point(int(std::min(l.a.x(), l.b.x())) - pad,
                                          int(std::min(l.a.y(), l.b.y())) - pad),
                                cv::Point(int(std::max(l.a.x(), l.b.x())) + pad + 1,
                                          int(std::max(l.a.y(), l.b.y())) + pad + 1)) &
                       cv::Rect(1, 1, f.edges.cols - 2, f.edges.rows - 2);
  const bool across_x = std::abs(normal.x()) >= std::abs(normal.y());
  std::vector<EdgePoint> points;
  for (int y = box.y; y < box.y + box.height; ++y)
    for (int x = box.x; x < box.x + box.width; ++x) {
      if (!f.edges.at<uchar>(y, x) || (!f.use.empty() && !f.use.at<uchar>(y, x))) continue;
      const Eigen::Vector2d p(x + 0.5, y + 0.5), d = p - l.a;
      const double along = d.dot(dir);
      if (along < 0 || along > length || std::abs(d.dot(normal)) > band + 1) continue;
      const Eigen::Vector2d g(f.gx.at<float>(y, x), f.gy.at<float>(y, x));
      const double gn = g.norm(), c = g.dot(normal) / std::max(gn, 1e-9);
      if (gn < 1e-6 || std::abs(c) < cos20) continue;
      const float m0 = f.magnitude.at<float>(y, x);
      const float m_minus =
          across_x ? f.magnitude.at<float>(y, x - 1) : f.magnitude.at<float>(y - 1, x);
      const float m_plus =
          across_x ? f.magnitude.at<float>(y, x + 1) : f.magnitude.at<float>(y + 1, x);
      const double shift = ParabolaPeakOffset(m_minus, m0, m_plus);
      const Eigen::Vector2d q =
          p + (across_x ? Eigen::Vector2d(shift, 0) : Eigen::Vector2d(0, shift));
      const double offset = (q - l.a).dot(normal);
      if (std::abs(offset) <= band) points.push_back({q, along, offset, c > 0 ? 1 : -1});
    }
  return points;
}

int MajorityPolarity(const std::vector<EdgePoint>& points) {
  int balance = 0;
  for (const EdgePoint& e : points) balance += e.sign;
  return balance >= 0 ? 1 : -1;
}

// The RMS distance of the points from their total least-squares line.
double RmsFromStraight(const std::vector<Eigen::Vector2d>& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= points.size();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  return std::sqrt(std::max(0.0, eig.eigenvalues()(0)) / points.size());
}

// The positions of the points of polarity `sign` whose offset lies within `band` of `centre`.
std::vector<Eigen::Vector2d> PointsAround(const std::vector<EdgePoint>& points, int sign,
                                          double centre, double band) {
  std::vector<Eigen::Vector2d> kept;
  for (const EdgePoint& e : points)
    if (e.sign == sign && std::abs(e.offset - centre) <= band) kept.push_back(e.p);
  return kept;
}

LineSet LongLines(const cv::Mat& gray, const cv::Mat& use, double min_length) {
  auto used = [&](const Eigen::Vector2d& p) {
    const int x = int(p.x()), y = int(p.y());
    return use.empty() || (x >= 0 && y >= 0 && x < use.cols && y < use.rows && use.at<uchar>(y, x));
  };
  LineSet segments;
  for (const LineSegment& s : DetectSegments(gray, LineDetector::kElsed, ElsedOptions{}))
    if (used(s.a) && used(s.b)) segments.push_back(s);
  return MergeLines(segments, 0.99, 4, 20, min_length);
}

cv::Mat ErodedUse(const cv::Mat& mask) {
  cv::Mat use;
  if (!mask.empty()) cv::erode(mask, use, cv::Mat(), cv::Point(-1, -1), 3);
  return use;
}

// Adds one line's RMS to the running figures (finished by Finish).
void AddLine(LineStraightness& s, double rms, double& sum, double& straight,
             double straight_rms = 0.5) {
  ++s.lines;
  sum += rms;
  s.rms_max = std::max(s.rms_max, rms);
  straight += rms <= straight_rms;
}
// `sum`: of the lines' RMS; `straight`: how many are within the straight limit.
void Finish(LineStraightness& s, double sum, double straight) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.rms_mean = s.lines ? sum / s.lines : nan;
  s.straight_fraction = s.lines ? straight / s.lines : nan;
  if (!s.lines) s.rms_max = nan;
}
}  // namespace

LineStraightness MeasureLineStraightness(const cv::Mat& image, const cv::Mat& mask,
                                         double min_length) {
  LineStraightness out;
  const cv::Mat use = ErodedUse(mask), gray = Gray(image);
  const LineSet lines = LongLines(gray, use, min_length);
  const EdgeField field = MakeEdgeField(gray, use);
  double sum = 0, straight = 0;
  for (const LineSegment& l : lines) {
    // The majority polarity, so that the other side of a thin bar does not count.
    const std::vector<EdgePoint> points = EdgePointsNear(field, l, 2.5);
    const std::vector<Eigen::Vector2d> kept =
        PointsAround(points, MajorityPolarity(points), 0, 2.5);
    if (kept.size() < 0.5 * l.Length()) continue;  // an edge seen over less than half its length
    AddLine(out, RmsFromStraight(kept), sum, straight);
  }
  Finish(out, sum, straight);
  return out;
}

LineStraightness MeasureTruthLines(const cv::Mat& truth, const cv::Mat& output, const cv::Mat& mask,
                                   double texels_per_px, double min_length, double straight_rms) {
  LineStraightness out;
  const double k = texels_per_px, band = 2.5 * k, search = 3 * k;
  const cv::Mat use = ErodedUse(mask), truth_gray = Gray(truth);
  const EdgeField truth_field = MakeEdgeField(truth_gray, use),
                  out_field = MakeEdgeField(Gray(output), use);
  double sum = 0, straight = 0;
  for (const LineSegment& l : LongLines(truth_gray, use, min_length * k)) {
    // A single straight edge in the truth: seen along most of its length, straight, and with no
    // parallel edge of its polarity within reach of the search below.
    const std::vector<EdgePoint> t = EdgePointsNear(truth_field, l, band + search);
    std::vector<EdgePoint> near;
    std::copy_if(t.begin(), t.end(), std::back_inserter(near),
                 [&](const EdgePoint& e) { return std::abs(e.offset) <= band; });
    const int sign = MajorityPolarity(near);
    const std::vector<Eigen::Vector2d> on_line = PointsAround(t, sign, 0, band);
    const size_t all_of_sign = PointsAround(t, sign, 0, band + search).size();
    if (on_line.size() < 0.8 * l.Length() || RmsFromStraight(on_line) > 0.25 * k ||
        all_of_sign - on_line.size() > 0.25 * on_line.size())
      continue;
    ++out.truth_lines;
    // The same edge in the output: the offset (within +-3 px of the true line) where most
    // edge pixels of its polarity lie; then piece by piece (about 50 output px each, so that a
    // step at a seam stays in), the offset within 2.5 px of that where most of the piece's lie,
    // and those within 1.5 px of it. A piece with too few (occluded, say) is left out.
    const std::vector<EdgePoint> o = EdgePointsNear(out_field, l, band + search);
    auto peak = [&](const std::vector<EdgePoint>& points, double from, double to) {
      double best_offset = 0;
      size_t best_count = 0;
      for (double d = from; d <= to; d += 0.25 * k) {
        const size_t n = PointsAround(points, sign, d, 0.5 * k).size();
        if (n > best_count) best_count = n, best_offset = d;
      }
      return best_offset;
    };
    const double line_offset = peak(o, -search, search);
    const int pieces = std::max(4, int(std::ceil(l.Length() / (50 * k))));
    std::vector<std::vector<EdgePoint>> in_piece(pieces);
    for (const EdgePoint& e : o)
      if (e.sign == sign)
        in_piece[std::min(pieces - 1, int(e.along / l.Length() * pieces))].push_back(e);
    std::vector<Eigen::Vector2d> found;
    for (const std::vector<EdgePoint>& piece : in_piece) {
      const std::vector<Eigen::Vector2d> kept =
          PointsAround(piece, sign, peak(piece, line_offset - band, line_offset + band), 1.5 * k);
      if (kept.size() >= 0.25 * l.Length() / pieces)
        found.insert(found.end(), kept.begin(), kept.end());
    }
    if (found.size() < 0.5 * l.Length()) {
      ++out.missing;
      continue;
    }
    AddLine(out, RmsFromStraight(found) / k, sum, straight, straight_rms);
  }
  Finish(out, sum, straight);
  return out;
}

LineStraightness CombineLineStraightness(const std::vector<LineStraightness>& parts) {
  LineStraightness all;
  double sum = 0, straight = 0;
  for (const LineStraightness& s : parts) {
    all.truth_lines += s.truth_lines;
    all.missing += s.missing;
    if (!s.lines) continue;
    all.lines += s.lines;
    sum += s.rms_mean * s.lines, straight += s.straight_fraction * s.lines;
    all.rms_max = std::max(all.rms_max, s.rms_max);
  }
  Finish(all, sum, straight);
  return all;
}

LineStraightness MeasureTextureLines(const TexturedModel& model, double min_length) {
  const std::vector<cv::Mat> masks = AtlasUseMasks(model);
  std::vector<LineStraightness> parts;
  for (size_t a = 0; a < model.atlases.size(); ++a)
    parts.push_back(MeasureLineStraightness(model.atlases[a], masks[a], min_length));
  return CombineLineStraightness(parts);
}

}  // namespace twintex
