#include "twintex/eval/line_straightness.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

// A dark region below the curve y = y0 + slope x + sag (1 - (2x/w - 1)^2), anti-aliased by
// supersampling, on 400 x 200 px.
cv::Mat EdgeImage(double slope, double sag) {
  const int w = 400, h = 200, ss = 4;
  cv::Mat big(h * ss, w * ss, CV_8UC1);
  for (int y = 0; y < big.rows; ++y)
    for (int x = 0; x < big.cols; ++x) {
      const double X = (x + 0.5) / ss, Y = (y + 0.5) / ss, t = 2 * X / w - 1;
      big.at<uchar>(y, x) = Y > 100 + slope * (X - 200) + sag * (1 - t * t) ? 60 : 200;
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

}  // namespace
}  // namespace twintex
