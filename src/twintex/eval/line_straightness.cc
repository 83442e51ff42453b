#include "twintex/eval/line_straightness.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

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

LineStraightness MeasureLineStraightness(const cv::Mat& image, const cv::Mat& mask, double min_length) {
  LineStraightness out;
  out.rms_mean = out.rms_max = out.straight_fraction = std::numeric_limits<double>::quiet_NaN();
  cv::Mat gray;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else gray = image;
  cv::Mat use;
  if (!mask.empty()) cv::erode(mask, use, cv::Mat(), cv::Point(-1, -1), 3);
  auto used = [&](const Eigen::Vector2d& p) {
    const int x = int(p.x()), y = int(p.y());
    return use.empty() || (x >= 0 && y >= 0 && x < use.cols && y < use.rows && use.at<uchar>(y, x));
  };
  LineSet segments;
  for (const LineSegment& s : DetectSegments(gray, LineDetector::kElsed, ElsedOptions{}))
    if (used(s.a) && used(s.b)) segments.push_back(s);
  const LineSet lines = MergeLines(segments, 0.99, 4, 20, min_length);
  if (lines.empty()) return out;
  cv::Mat edges, gx, gy, smooth;
  cv::GaussianBlur(gray, smooth, cv::Size(5, 5), 1.0);
  cv::Canny(smooth, edges, 30, 90);
  cv::Sobel(smooth, gx, CV_32F, 1, 0);
  cv::Sobel(smooth, gy, CV_32F, 0, 1);
  cv::Mat magnitude;
  cv::magnitude(gx, gy, magnitude);
  const double cos20 = std::cos(20 * M_PI / 180);
  double sum = 0;
  size_t straight = 0;
  out.rms_max = 0;
  for (const LineSegment& l : lines) {
    const Eigen::Vector2d dir = (l.b - l.a).normalized(), normal(-dir.y(), dir.x());
    const double length = l.Length();
    // Candidate pixels in the band around the line, with their polarity.
    std::vector<Eigen::Vector2d> points;
    std::vector<int> sign;
    const cv::Rect box = cv::Rect(cv::Point(int(std::min(l.a.x(), l.b.x())) - 4, int(std::min(l.a.y(), l.b.y())) - 4),
                                  cv::Point(int(std::max(l.a.x(), l.b.x())) + 5, int(std::max(l.a.y(), l.b.y())) + 5)) &
                         cv::Rect(1, 1, gray.cols - 2, gray.rows - 2);
    for (int y = box.y; y < box.y + box.height; ++y)
      for (int x = box.x; x < box.x + box.width; ++x) {
        if (!edges.at<uchar>(y, x) || (!use.empty() && !use.at<uchar>(y, x))) continue;
        const Eigen::Vector2d p(x + 0.5, y + 0.5), d = p - l.a;
        const double along = d.dot(dir);
        if (along < 0 || along > length || std::abs(d.dot(normal)) > 2.5) continue;
        const Eigen::Vector2d g(gx.at<float>(y, x), gy.at<float>(y, x));
        const double gn = g.norm(), c = g.dot(normal) / std::max(gn, 1e-9);
        if (gn < 1e-6 || std::abs(c) < cos20) continue;
        // Sub-pixel: the parabola peak of the magnitude across the edge (along the axis nearer
        // the normal).
        const bool across_x = std::abs(normal.x()) >= std::abs(normal.y());
        const float m0 = magnitude.at<float>(y, x);
        const float m_minus = across_x ? magnitude.at<float>(y, x - 1) : magnitude.at<float>(y - 1, x);
        const float m_plus = across_x ? magnitude.at<float>(y, x + 1) : magnitude.at<float>(y + 1, x);
        const double den = m_minus - 2.0 * m0 + m_plus;
        double offset = den < 0 ? 0.5 * (m_minus - m_plus) / den : 0;
        offset = std::clamp(offset, -0.5, 0.5);
        points.push_back(p + (across_x ? Eigen::Vector2d(offset, 0) : Eigen::Vector2d(0, offset)));
        sign.push_back(c > 0 ? 1 : -1);
      }
    int balance = 0;
    for (int s : sign) balance += s;
    const int majority = balance >= 0 ? 1 : -1;
    std::vector<Eigen::Vector2d> kept;
    for (size_t i = 0; i < points.size(); ++i)
      if (sign[i] == majority) kept.push_back(points[i]);
    if (kept.size() < 0.5 * length) continue;  // an edge seen over less than half its length
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : kept) mean += p;
    mean /= kept.size();
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& p : kept) cov += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    const double rms = std::sqrt(std::max(0.0, eig.eigenvalues()(0)) / kept.size());
    ++out.lines;
    sum += rms;
    out.rms_max = std::max(out.rms_max, rms);
    straight += rms <= 0.5;
  }
  if (out.lines == 0) {
    out.rms_max = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  out.rms_mean = sum / out.lines;
  out.straight_fraction = double(straight) / out.lines;
  return out;
}

LineStraightness MeasureTextureLines(const TexturedModel& model, double min_length) {
  const std::vector<cv::Mat> masks = AtlasUseMasks(model);
  LineStraightness all;
  double sum = 0, straight = 0;
  all.rms_max = 0;
  for (size_t a = 0; a < model.atlases.size(); ++a) {
    const LineStraightness s = MeasureLineStraightness(model.atlases[a], masks[a], min_length);
    if (!s.lines) continue;
    all.lines += s.lines;
    sum += s.rms_mean * s.lines, straight += s.straight_fraction * s.lines;
    all.rms_max = std::max(all.rms_max, s.rms_max);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  all.rms_mean = all.lines ? sum / all.lines : nan;
  all.straight_fraction = all.lines ? straight / all.lines : nan;
  if (!all.lines) all.rms_max = nan;
  return all;
}

}  // namespace twintex
