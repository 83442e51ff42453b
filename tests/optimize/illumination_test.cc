#include "twintex/optimize/illumination.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "twintex/stitch/seams.h"

namespace twintex {
namespace {

// One textured scene seen by three photos, each a window of it with its own exposure; they
// overlap in a chain 0-1-2.
struct Chain {
  std::vector<cv::Mat> images, masks;
  cv::Mat labels;
};

Chain MakeChain(const std::vector<std::pair<double, double>>& exposure) {
  // A texture whose brightness spans most of the range (bright and dark stripes plus noise).
  cv::Mat scene(120, 300, CV_8UC3);
  cv::randu(scene, cv::Scalar::all(0), cv::Scalar::all(40));
  for (int x = 0; x < scene.cols; ++x)
    scene.col(x) += cv::Scalar::all(40 + 120 * ((x / 7) % 2) + (x % 7) * 5);
  Chain c;
  c.labels = cv::Mat(scene.size(), CV_32S, cv::Scalar(-1));
  for (int k = 0; k < 3; ++k) {
    cv::Mat mask(scene.size(), CV_8UC1, cv::Scalar(0));
    mask(cv::Rect(k * 90, 0, 120, 120)).setTo(255);
    cv::Mat img;
    scene.convertTo(img, CV_8UC3, exposure[k].first, exposure[k].second);
    img.setTo(cv::Scalar::all(0), mask == 0);
    c.images.push_back(img), c.masks.push_back(mask);
    c.labels(cv::Rect(k * 90 + (k ? 15 : 0), 0, k == 2 ? 105 : 90 - (k ? 15 : 0) + 15, 120))
        .setTo(k);
  }
  return c;
}

TEST(IlluminationTest, AChainOfThreeExposuresComesBackToTheReference) {
  Chain c = MakeChain({{1.0, 0}, {0.8, 10}, {1.25, -15}});
  const double before = SeamBrightnessStep(c.images, c.masks, c.labels).mean;
  IlluminationOptions o;
  IlluminationReport r;
  AdjustIllumination(&c.images, c.masks, o, &r);
  const double after = SeamBrightnessStep(c.images, c.masks, c.labels).mean;
  EXPECT_GT(before, 8);
  EXPECT_LT(after, 0.25 * before);
  EXPECT_EQ(r.pairs, 2);
  EXPECT_NEAR(r.gain[1], 1 / 0.8, 0.08);
  EXPECT_NEAR(r.gain[2], 1 / 1.25, 0.08);
  EXPECT_EQ(r.gain[0], 1.0);
}

TEST(IlluminationTest, DisabledOrAloneLeavesTheImages) {
  Chain c = MakeChain({{1.0, 0}, {0.8, 10}, {1.25, -15}});
  const cv::Mat copy = c.images[1].clone();
  IlluminationOptions o;
  o.enabled = false;
  AdjustIllumination(&c.images, c.masks, o);
  EXPECT_EQ(cv::norm(copy, c.images[1], cv::NORM_INF), 0);
  std::vector<cv::Mat> one = {c.images[1]};
  AdjustIllumination(&one, {c.masks[1]}, IlluminationOptions{});
  EXPECT_EQ(cv::norm(copy, one[0], cv::NORM_INF), 0);
}

// Where two photos show mostly different things in their overlap (what stands off the plane,
// seen from two sides), the fitted gain shrinks towards 0 and the image would lose its
// contrast: such a gain is not taken (seed 3's ground: four photos mapped to 0.2-0.26 V + 0.36).
TEST(IlluminationTest, AGainThatWouldFlattenAnImageIsNotTaken) {
  cv::Mat a(120, 200, CV_8UC3), noise(120, 200, CV_8UC3);
  cv::randu(a, cv::Scalar::all(20), cv::Scalar::all(235));
  cv::randu(noise, cv::Scalar::all(20), cv::Scalar::all(235));
  cv::Mat b;
  cv::addWeighted(a, 0.2, noise, 0.8, 0, b);  // 20 % shared content
  std::vector<cv::Mat> images = {a, b.clone()};
  const std::vector<cv::Mat> masks(2, cv::Mat(a.size(), CV_8UC1, cv::Scalar(255)));
  IlluminationOptions o;
  o.histogram = o.local = false;
  IlluminationReport r;
  AdjustIllumination(&images, masks, o, &r);
  EXPECT_EQ(r.gain[1], 1.0);
  EXPECT_EQ(cv::norm(images[1], b, cv::NORM_INF), 0);
}

}  // namespace
}  // namespace twintex
