#include "twintex/stitch/reference_registration.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

// A facade-like texture: random rectangles (windows) on noise.
cv::Mat Facade(int w, int h, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat img(h, w, CV_8UC1);
  rng.fill(img, cv::RNG::UNIFORM, 90, 130);
  for (int k = 0; k < 60; ++k) {
    const int x = rng.uniform(0, w - 30), y = rng.uniform(0, h - 40);
    cv::rectangle(img, cv::Rect(x, y, rng.uniform(10, 30), rng.uniform(15, 40)),
                  cv::Scalar(rng.uniform(20, 230)), cv::FILLED);
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.8);
  return img;
}

cv::Mat Shifted(const cv::Mat& img, double dx, double dy) {
  cv::Mat out;
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::warpAffine(img, out, M, img.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

// The photo's content lies 3.4 px left and 2.2 px below where the reference has it; the two
// cover different, overlapping parts of the plane, and the photo is darker.
TEST(ReferenceRegistrationTest, RecoversTheShiftToTheReference) {
  const cv::Mat truth = Facade(400, 300, 7);
  const cv::Mat photo = Shifted(truth, -3.4, 2.2) * 0.7;
  cv::Mat mask(truth.size(), CV_8UC1, cv::Scalar(0)), reference_mask = mask.clone();
  mask(cv::Rect(120, 0, 280, 300)).setTo(255);
  reference_mask(cv::Rect(0, 0, 300, 300)).setTo(255);
  const ReferenceRegistration r = RegisterToReference(photo, mask, truth, reference_mask, 10);
  ASSERT_TRUE(r.determined);
  EXPECT_NEAR(r.shift.x(), 3.4, 0.25);
  EXPECT_NEAR(r.shift.y(), -2.2, 0.25);
  EXPECT_GT(r.score, 0.8);
}

TEST(ReferenceRegistrationTest, UnrelatedContentOrTooLittleOverlapIsNotDetermined) {
  const cv::Mat a = Facade(400, 300, 7), b = Facade(400, 300, 8);
  const cv::Mat all(a.size(), CV_8UC1, cv::Scalar(255));
  EXPECT_FALSE(RegisterToReference(a, all, b, all, 10).determined);
  cv::Mat corner(a.size(), CV_8UC1, cv::Scalar(0));
  corner(cv::Rect(0, 0, 60, 60)).setTo(255);  // eroded by the radius: 40 x 40 < 2500 texels
  EXPECT_FALSE(RegisterToReference(a, all, a, corner, 10).determined);
}

}  // namespace
}  // namespace twintex
