// Line detection on images with known edges: positions, angles and lengths are ground truth.
#include "twintex/lines/line_detector.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

namespace twintex {
namespace {

// A grey image with a bright rectangle [x0,x1] x [y0,y1] (continuous coordinates, supersampled
// so that edges are exact at sub-pixel level), plus noise.
cv::Mat Rectangle(double x0, double y0, double x1, double y1, double angle_deg = 0) {
  const int W = 320, H = 240, S = 8;
  cv::Mat big(H * S, W * S, CV_8UC1, cv::Scalar(60));
  const cv::Point2f c((x0 + x1) / 2 * S, (y0 + y1) / 2 * S);
  const cv::RotatedRect r(c, cv::Size2f((x1 - x0) * S, (y1 - y0) * S),
                          static_cast<float>(angle_deg));
  cv::Point2f p[4];
  r.points(p);
  std::vector<cv::Point> poly;
  for (const auto& q : p) poly.emplace_back(cvRound(q.x), cvRound(q.y));
  cv::fillConvexPoly(big, poly, cv::Scalar(200));
  cv::Mat img;
  cv::resize(big, img, cv::Size(W, H), 0, 0, cv::INTER_AREA);
  cv::Mat noise(img.size(), CV_16S);
  cv::randn(noise, 0, 2);
  img.convertTo(img, CV_16S);
  img += noise;
  img.convertTo(img, CV_8U);
  return img;
}

// The detected segment nearest to `truth` in angle and position, with its end-point distance.
double BestMatch(const LineSet& found, const LineSegment& truth, double* coverage) {
  double best = 1e9;
  *coverage = 0;
  for (const LineSegment& s : found) {
    if (AngleDeg(s, truth) > 2) continue;
    const double d = EndPointDistance(s, truth);
    if (d < best) {
      best = d;
      const double w0 = std::clamp(truth.Parameter(s.a), 0.0, 1.0),
                   w1 = std::clamp(truth.Parameter(s.b), 0.0, 1.0);
      *coverage = std::abs(w1 - w0);
    }
  }
  return best;
}

class DetectorTest : public ::testing::TestWithParam<LineDetector> {};

TEST_P(DetectorTest, FindsTheFourEdgesOfARectangleToSubPixelAccuracy) {
  const cv::Mat img = Rectangle(60.0, 50.0, 260.0, 190.0);
  const LineSet found = DetectSegments(img, GetParam());
  const LineSegment edges[4] = {{{60, 50}, {260, 50}},
                                {{260, 50}, {260, 190}},
                                {{260, 190}, {60, 190}},
                                {{60, 190}, {60, 50}}};
  for (const LineSegment& e : edges) {
    double coverage = 0;
    const double d = BestMatch(found, e, &coverage);
    EXPECT_LT(d, 0.6) << "edge (" << e.a.transpose() << ") - (" << e.b.transpose() << ")";
    EXPECT_GT(coverage, 0.85);
  }
}

TEST_P(DetectorTest, MeasuresTheAngleOfATiltedEdge) {
  const cv::Mat img = Rectangle(60.0, 50.0, 260.0, 190.0, 7.0);
  const LineSet found = DetectSegments(img, GetParam());
  size_t near_7 = 0;
  for (const LineSegment& s : found) {
    if (s.Length() < 100) continue;
    double a = std::atan2(s.b.y() - s.a.y(), s.b.x() - s.a.x()) * 180 / M_PI;
    while (a < -45) a += 90;
    while (a >= 45) a -= 90;
    EXPECT_NEAR(a, 7.0, 0.3);
    ++near_7;
  }
  EXPECT_GE(near_7, 3u);
}

INSTANTIATE_TEST_SUITE_P(ElsedAndLsd, DetectorTest,
                         ::testing::Values(LineDetector::kElsed, LineDetector::kLsd));

TEST(ElsedTest, JumpsOverASmallGap) {
  cv::Mat img(100, 300, CV_8UC1, cv::Scalar(60));
  cv::rectangle(img, cv::Point(20, 50), cv::Point(280, 99), cv::Scalar(200), cv::FILLED);
  // The edge's contrast fades to nothing around x = 150 (a gap of about 5 px below the
  // gradient threshold) without creating edges across it.
  for (int x = 140; x <= 160; ++x)
    for (int y = 50; y < 100; ++y)
      img.at<uchar>(y, x) =
          cv::saturate_cast<uchar>(60 + 140 * std::min(1.0, std::abs(x - 150) / 10.0));
  ElsedOptions with_jumps, without;
  without.max_jump = 0;
  auto longest = [&](const ElsedOptions& o) {
    double l = 0;
    for (const LineSegment& s : DetectElsed(img, o))
      if (AngleDeg(s, {{0, 0}, {1, 0}}) < 2 && std::abs(s.a.y() - 50) < 1.5)
        l = std::max(l, s.Length());
    return l;
  };
  EXPECT_GT(longest(with_jumps), 240);
  EXPECT_LT(longest(without), 140);
}

TEST(ElsedTest, RejectsTexturedNoise) {
  cv::Mat img(200, 200, CV_8UC1);
  cv::randu(img, 0, 255);
  ElsedOptions o;
  o.min_length = 30;
  EXPECT_LE(DetectElsed(img, o).size(), 2u);
}

TEST(LineDetectorTest, ParsesNames) {
  EXPECT_EQ(ParseLineDetector("elsed"), LineDetector::kElsed);
  EXPECT_EQ(ParseLineDetector("lsd"), LineDetector::kLsd);
  EXPECT_THROW(ParseLineDetector("hough"), std::invalid_argument);
}

}  // namespace
}  // namespace twintex
