#include "twintex/eval/line_straightness.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

// A dark region below the curve y = y0 + slope x + sag (1 - (2x/w - 1)^2) (+ step right of the
// middle), anti-aliased by supersampling, on 400 x 200 px.
cv::Mat EdgeImage(double slope, double sag, double y0 = 100, double step = 0) {
  const int w = 400, h = 200, ss = 4;
  cv::Mat big(h * ss, w * ss, CV_8UC1);
  for (int y = 0; y < big.rows; ++y)
    for (int x = 0; x < big.cols; ++x) {
      const double X = (x + 0.5) / ss, Y = (y + 0.5) / ss, t = 2 * X / w - 1;
      const double edge = y0 + slope * (X - 200) + sag * (1 - t * t) + (X > 200 ? step : 0);
      big.at<uchar>(y, x) = Y > edge ? 60 : 200;
    }
  cv::Mat img;
  cv::resize(big, img, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  return img;
}

TEST(LineStraightnessTest, AStraightTiltedEdgeIsStraight) {
  const LineStraightness s = MeasureLineStraightness(EdgeImage(0.07, 0));
  ASSERT_EQ(s.lines, 1u);
  EXPECT_LT(s.rms_mean, 0.2);
  EXPECT_EQ(s.straight_fraction, 1.0);
}

TEST(LineStraightnessTest, ABentEdgeIsNot) {
  // A sag of 3 px over 400 px: RMS of the parabola about its best line is about 0.9 px.
  const LineStraightness s = MeasureLineStraightness(EdgeImage(0.07, 3));
  ASSERT_EQ(s.lines, 1u);
  EXPECT_GT(s.rms_mean, 0.6);
  EXPECT_LT(s.rms_mean, 1.3);
  EXPECT_EQ(s.straight_fraction, 0.0);
}

TEST(LineStraightnessTest, LinesOutsideTheMaskAndShortLinesAreLeftOut) {
  const cv::Mat img = EdgeImage(0.0, 0);
  cv::Mat mask(img.size(), CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 0, 400, 60)).setTo(255);  // above the edge
  EXPECT_EQ(MeasureLineStraightness(img, mask).lines, 0u);
  EXPECT_TRUE(std::isnan(MeasureLineStraightness(img, mask).rms_mean));
  EXPECT_EQ(MeasureLineStraightness(img, {}, 500).lines, 0u);
}

TEST(TruthLinesTest, TheTruthItselfIsStraight) {
  const cv::Mat truth = EdgeImage(0.07, 0);
  const LineStraightness s = MeasureTruthLines(truth, truth, {}, 1.0);
  EXPECT_EQ(s.truth_lines, 1u);
  ASSERT_EQ(s.lines, 1u);
  EXPECT_LT(s.rms_mean, 0.1);
}

TEST(TruthLinesTest, AShiftedEdgeIsStraightABentOrBrokenOneIsNot) {
  const cv::Mat truth = EdgeImage(0.07, 0);
  const LineStraightness shifted = MeasureTruthLines(truth, EdgeImage(0.07, 0, 101.5), {}, 1.0);
  ASSERT_EQ(shifted.lines, 1u);
  EXPECT_LT(shifted.rms_mean, 0.2);
  const LineStraightness bent = MeasureTruthLines(truth, EdgeImage(0.07, 3), {}, 1.0);
  ASSERT_EQ(bent.lines, 1u);
  EXPECT_GT(bent.rms_mean, 0.6);
  // A 3 px step half way (a seam between misaligned photos): RMS about 3 / 4 px.
  const LineStraightness broken = MeasureTruthLines(truth, EdgeImage(0.07, 0, 100, 3), {}, 1.0);
  ASSERT_EQ(broken.lines, 1u);
  EXPECT_NEAR(broken.rms_mean, 0.75, 0.15);
  EXPECT_EQ(broken.straight_fraction, 0.0);
}

TEST(TruthLinesTest, ACoarserOutputIsMeasuredInItsOwnTexels) {
  // The same bent edge, rendered at twice the raster's texel: its RMS halves in output texels.
  cv::Mat bent2;
  cv::resize(EdgeImage(0.07, 6), bent2, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
  cv::resize(bent2, bent2, cv::Size(400, 200), 0, 0, cv::INTER_LINEAR);
  const LineStraightness a = MeasureTruthLines(EdgeImage(0.07, 0), bent2, {}, 2.0, 150);
  const LineStraightness b = MeasureTruthLines(EdgeImage(0.07, 0), EdgeImage(0.07, 6), {}, 1.0);
  ASSERT_EQ(a.lines, 1u);
  ASSERT_EQ(b.lines, 1u);
  EXPECT_NEAR(a.rms_mean, b.rms_mean / 2, 0.25 * b.rms_mean);
}

TEST(TruthLinesTest, AnEdgeTheOutputLacksIsMissingAndTwoNearEdgesAreNoTruthLine) {
  const cv::Mat truth = EdgeImage(0.0, 0);
  const LineStraightness blank =
      MeasureTruthLines(truth, cv::Mat(truth.size(), CV_8UC1, cv::Scalar(128)), {}, 1.0);
  EXPECT_EQ(blank.truth_lines, 1u);
  EXPECT_EQ(blank.missing, 1u);
  EXPECT_EQ(blank.lines, 0u);
  EXPECT_TRUE(std::isnan(blank.rms_mean));
  // Two collinear edges 2 px apart (left half, right half) are not one straight edge.
  const cv::Mat two = EdgeImage(0.0, 0, 100, 2);
  EXPECT_EQ(MeasureTruthLines(two, two, {}, 1.0).truth_lines, 0u);
}

}  // namespace
}  // namespace twintex
