#include "twintex/stitch/seams.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

// A textured scene; `gain` brightens it (a second photo with another exposure).
cv::Mat Scene(double gain) {
  cv::Mat img(120, 200, CV_8UC3);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<cv::Vec3b>(y, x) =
          cv::Vec3b(cv::saturate_cast<uchar>(gain * (80 + 40 * std::sin(x * 0.2))),
                    cv::saturate_cast<uchar>(gain * (90 + 30 * std::cos(y * 0.15))),
                    cv::saturate_cast<uchar>(gain * 100));
  return img;
}

TEST(SeamsTest, GraphCutCoversTheUnionAndCutsInsideTheOverlap) {
  const cv::Mat a = Scene(1.0), b = Scene(1.0);
  cv::Mat ma(a.size(), CV_8UC1, cv::Scalar(0)), mb = ma.clone();
  ma(cv::Rect(0, 0, 120, 120)).setTo(255);
  mb(cv::Rect(80, 0, 120, 120)).setTo(255);
  double cost = -1;
  const cv::Mat take = GraphCutSeam(a, ma, b, mb, 20, &cost);
  // b's own pixels are taken, a's own are not, and the overlap far from b's region stays a's.
  EXPECT_EQ(cv::countNonZero(take(cv::Rect(120, 0, 80, 120))), 80 * 120);
  EXPECT_EQ(cv::countNonZero(take(cv::Rect(0, 0, 80, 120))), 0);
  EXPECT_EQ(cv::countNonZero(take(cv::Rect(80, 0, 19, 120))), 0);
  EXPECT_GE(cost, 0);
  // Identical content: the cut costs only the per-edge constant, the seam is one column.
  EXPECT_LT(cost, 2 * 120 + 1);
}

TEST(SeamsTest, GraphCutAvoidsAnObjectInTheOverlap) {
  const cv::Mat a = Scene(1.0);
  cv::Mat b = Scene(1.0);
  // An object only b sees, inside the overlap near b's region: the seam goes around it.
  cv::rectangle(b, cv::Rect(100, 40, 10, 40), cv::Scalar(0, 0, 255), cv::FILLED);
  cv::Mat ma(a.size(), CV_8UC1, cv::Scalar(0)), mb = ma.clone();
  ma(cv::Rect(0, 0, 120, 120)).setTo(255);
  mb(cv::Rect(80, 0, 120, 120)).setTo(255);
  const cv::Mat take = GraphCutSeam(a, ma, b, mb, 30);
  EXPECT_EQ(cv::countNonZero(take(cv::Rect(100, 40, 10, 40))), 0);
}

TEST(SeamsTest, PoissonBlendingRemovesTheBrightnessStepAwayFromTheStrip) {
  const cv::Mat a = Scene(1.0), b = Scene(1.25);
  cv::Mat ma(a.size(), CV_8UC1, cv::Scalar(255)), mb = ma.clone();
  cv::Mat labels(a.size(), CV_32S, cv::Scalar(0));
  labels(cv::Rect(100, 0, 100, 120)).setTo(1);
  BlendReport r;
  const cv::Mat out = PoissonBlendSeams({a, b}, {ma, mb}, labels, 20, &r);
  EXPECT_GT(r.seam_step_before, 10);
  EXPECT_LT(r.seam_step_after, 0.25 * r.seam_step_before);
  EXPECT_GT(r.unknowns, 0u);
  // Outside the strip the composite is unchanged.
  cv::Mat diff;
  cv::absdiff(out(cv::Rect(0, 0, 75, 120)), a(cv::Rect(0, 0, 75, 120)), diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);
  cv::absdiff(out(cv::Rect(125, 0, 75, 120)), b(cv::Rect(125, 0, 75, 120)), diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);
}

// Two photos with the same exposure of a facade that is dark left of x = 100 and bright right
// of it; the overlap is x in [90, 110) and the seam near its left edge, at x = 95. The step is
// measured on the texels both photos cover, so the facade's own change does not count; an exposure
// difference does.
TEST(SeamsTest, BrightnessStepComparesThePhotosWhereBothSeeTheFacade) {
  cv::Mat facade(60, 200, CV_8UC3, cv::Scalar::all(60));
  facade(cv::Rect(100, 0, 100, 60)).setTo(cv::Scalar::all(180));
  cv::Mat left_mask(60, 200, CV_8UC1, cv::Scalar(0)), right_mask = left_mask.clone();
  left_mask(cv::Rect(0, 0, 110, 60)).setTo(255);
  right_mask(cv::Rect(90, 0, 110, 60)).setTo(255);
  cv::Mat labels(60, 200, CV_32S, cv::Scalar(0));
  labels(cv::Rect(95, 0, 105, 60)).setTo(1);
  cv::Mat left = facade.clone(), right = facade.clone();
  left.setTo(cv::Scalar::all(0), left_mask == 0), right.setTo(cv::Scalar::all(0), right_mask == 0);
  const SeamBrightness same = SeamBrightnessStep({left, right}, {left_mask, right_mask}, labels);
  EXPECT_LT(same.mean, 0.5);
  cv::Mat brighter;
  right.convertTo(brighter, CV_8UC3, 1.0, 20);
  brighter.setTo(cv::Scalar::all(0), right_mask == 0);
  const SeamBrightness step = SeamBrightnessStep({left, brighter}, {left_mask, right_mask}, labels);
  EXPECT_NEAR(step.mean, 20, 1.5);
  EXPECT_NEAR(step.median, 20, 1.5);
  // An object in one photo only, over the top 8 of its 60 rows, moves the mean but not the median.
  cv::Mat occluded = right.clone();
  occluded(cv::Rect(80, 0, 40, 8)).setTo(cv::Scalar::all(250));
  occluded.setTo(cv::Scalar::all(0), right_mask == 0);
  const SeamBrightness object =
      SeamBrightnessStep({left, occluded}, {left_mask, right_mask}, labels);
  EXPECT_GT(object.mean, 8);
  EXPECT_LT(object.median, 1.5);
}

}  // namespace
}  // namespace twintex
