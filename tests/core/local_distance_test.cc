// core/local_distance: per-tile distance transforms give the whole mask's distances wherever
// they are within the reach.
#include "twintex/core/local_distance.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

// A mask over several tiles: mostly set, with blobs, a thin line, lone pixels and a notch at the
// border unset.
cv::Mat Mask(cv::Size size, int seed) {
  cv::Mat m(size, CV_8UC1, cv::Scalar(255));
  cv::RNG rng(seed);
  for (int k = 0; k < 6; ++k)
    cv::circle(m, {rng.uniform(0, size.width), rng.uniform(0, size.height)}, rng.uniform(1, 20),
               cv::Scalar(0), cv::FILLED);
  cv::line(m, {10, size.height - 5}, {size.width - 20, 30}, cv::Scalar(0), 1);
  for (int k = 0; k < 20; ++k)
    m.at<uchar>(rng.uniform(0, size.height), rng.uniform(0, size.width)) = 0;
  m(cv::Rect(size.width / 2, 0, 3, 12)).setTo(0);
  return m;
}

// cv::distanceTransform over the whole mask, the border as `outside` says, capped at reach + 1.
cv::Mat Expected(const cv::Mat& mask, int reach, Outside outside) {
  cv::Mat distance;
  if (outside == Outside::kZero) {
    cv::Mat padded;
    cv::copyMakeBorder(mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::distanceTransform(padded, distance, cv::DIST_L2, cv::DIST_MASK_5);
    distance = distance(cv::Rect(1, 1, mask.cols, mask.rows)).clone();
  } else {
    cv::distanceTransform(mask, distance, cv::DIST_L2, cv::DIST_MASK_5);
  }
  return cv::min(distance, reach + 1);
}

int Differences(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::compare(a, b, diff, cv::CMP_NE);
  return cv::countNonZero(diff);
}

TEST(LocalDistanceTest, EqualsTheWholeMasksTransformWithinTheReach) {
  for (int seed : {1, 2, 3})
    for (int reach : {0, 1, 8, 40})
      for (Outside outside : {Outside::kZero, Outside::kNothing}) {
        const cv::Mat mask = Mask({333, 271}, seed);
        const cv::Mat expected = Expected(mask, reach, outside);
        EXPECT_EQ(Differences(DistanceWithin(mask, reach, outside), expected), 0)
            << "seed " << seed << " reach " << reach;
        const cv::Range rows(70, 201);
        EXPECT_EQ(Differences(DistanceWithin(mask, reach, outside, rows), expected.rowRange(rows)),
                  0)
            << "seed " << seed << " reach " << reach << " rows";
        EXPECT_EQ(Differences(WithinDistance(mask, reach, outside), expected <= reach), 0)
            << "seed " << seed << " reach " << reach << " within";
      }
}

TEST(LocalDistanceTest, TheBorderCountsOnlyAsZeroWhenAsked) {
  const cv::Mat all(300, 300, CV_8UC1, cv::Scalar(255));
  const cv::Mat zero_beyond = DistanceWithin(all, 8, Outside::kZero);
  EXPECT_FLOAT_EQ(zero_beyond.at<float>(0, 150), 1.0f);
  EXPECT_FLOAT_EQ(zero_beyond.at<float>(150, 150), 9.0f);
  EXPECT_EQ(cv::countNonZero(WithinDistance(all, 8, Outside::kNothing)), 0);
  EXPECT_EQ(cv::countNonZero(WithinDistance(all, 8, Outside::kZero)), 300 * 300 - 284 * 284);
}

}  // namespace
}  // namespace twintex
