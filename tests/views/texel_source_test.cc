// views/texel_source: of the views that resolve a texel nearly as finely as the finest, the most
// frontal one gives it.
#include "twintex/views/texel_source.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

// A candidate over a 64 x 32 raster in 8-texel cells: resolution and cos_angle rise to the right
// (slope per cell) from `resolution` and `cos_angle` at the left.
ProjectedImage Candidate(float resolution, float resolution_slope, float cos_angle,
                         float cos_slope) {
  ProjectedImage p;
  p.resolution_cell = 8;
  p.resolution = cv::Mat(4, 8, CV_32F);
  p.cos_angle = cv::Mat(4, 8, CV_32F);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 8; ++x) {
      p.resolution.at<float>(y, x) = resolution + resolution_slope * x;
      p.cos_angle.at<float>(y, x) = cos_angle + cos_slope * x;
    }
  p.mask = cv::Mat(32, 64, CV_8UC1, cv::Scalar(255));
  return p;
}

TEST(TexelSourceTest, TheMostFrontalOfNearlyTheFinestPerCell) {
  PlaneCandidates c;
  // 0: fine everywhere (100), oblique (0.5). 1: frontal (0.9), resolution 20 at the left rising
  // by 10 per cell, so at least half of 100 from the fourth cell on.
  c.region = cv::Mat(32, 64, CV_8UC1, cv::Scalar(255));
  c.images = {Candidate(100, 0, 0.5f, 0), Candidate(20, 10, 0.9f, 0)};
  const cv::Mat s = ChooseTexelSources(c, {0, 1}, 0.5);
  ASSERT_EQ(s.type(), CV_16S);
  for (int cell = 0; cell < 8; ++cell)
    EXPECT_EQ(s.at<int16_t>(10, cell * 8 + 3), 20 + 10 * cell >= 50 ? 1 : 0) << "cell " << cell;
  // Ratio 1: the finest alone.
  EXPECT_EQ(cv::countNonZero(ChooseTexelSources(c, {0, 1}, 1.0) == 0), 64 * 32);
  // Ratio 0: the most frontal alone.
  EXPECT_EQ(cv::countNonZero(ChooseTexelSources(c, {0, 1}, 0.0) == 1), 64 * 32);
}

TEST(TexelSourceTest, OnlySeenTexelsAndNoneWhereNoViewSees) {
  PlaneCandidates c;
  c.region = cv::Mat(32, 64, CV_8UC1, cv::Scalar(255));
  c.images = {Candidate(100, 0, 0.5f, 0), Candidate(100, 0, 0.9f, 0)};
  c.images[0].mask.setTo(0);
  c.images[0].mask(cv::Rect(0, 0, 40, 32)).setTo(255);
  c.images[1].mask.setTo(0);
  c.images[1].mask(cv::Rect(48, 0, 16, 32)).setTo(255);
  const cv::Mat s = ChooseTexelSources(c, {0, 1}, 0.5);
  EXPECT_EQ(cv::countNonZero(s == 0), 40 * 32);
  EXPECT_EQ(cv::countNonZero(s == 1), 16 * 32);
  EXPECT_EQ(cv::countNonZero(s == -1), 8 * 32);
  // A candidate that sees no texel takes no part.
  c.images[1].mask.setTo(0);
  EXPECT_EQ(cv::countNonZero(ChooseTexelSources(c, {0, 1}, 0.5) == 1), 0);
}

// Blending into the raster without its margin gives the same texels as blending the whole raster
// and cropping it (the stitching path blends the cropped frontal composition): over several
// bands of rows, with feathered edges inside and at the margin.
TEST(TexelSourceTest, BlendIntoTheRasterWithoutItsMarginIsTheCroppedBlend) {
  const int w = 96, h = 200, margin = 12;
  PlaneCandidates c;
  c.region = cv::Mat(h, w, CV_8UC1, cv::Scalar(255));
  for (int j = 0; j < 2; ++j) {
    ProjectedImage p;
    p.resolution_cell = 8;
    p.resolution = cv::Mat(h / 8, w / 8, CV_32F, cv::Scalar(100));
    p.cos_angle = cv::Mat(h / 8, w / 8, CV_32F, cv::Scalar(j ? 0.9 : 0.6));
    p.image = cv::Mat(h, w, CV_8UC3);
    cv::randu(p.image, cv::Scalar::all(0), cv::Scalar::all(255));
    p.mask = cv::Mat(h, w, CV_8UC1, cv::Scalar(0));
    // 0 sees the left part and 1 a band across the middle, so that the two overlap and each
    // view's edge runs through the inner texels.
    p.mask(j ? cv::Rect(30, 50, 66, 120) : cv::Rect(0, 0, 70, 200)).setTo(255);
    c.images.push_back(p);
  }
  cv::Mat whole(h, w, CV_8UC3, cv::Scalar::all(7));
  BlendTexelSources(c, 0.5, 8, &whole);
  const cv::Rect inner(margin, margin, w - 2 * margin, h - 2 * margin);
  cv::Mat cropped = cv::Mat(h, w, CV_8UC3, cv::Scalar::all(7))(inner).clone();
  BlendTexelSources(c, 0.5, 8, &cropped, margin);
  cv::Mat diff;
  cv::absdiff(whole(inner), cropped, diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);
  // And the blend did something: the overlap is neither view alone.
  cv::absdiff(whole(cv::Rect(40, 100, 20, 20)), c.images[1].image(cv::Rect(40, 100, 20, 20)), diff);
  EXPECT_GT(cv::countNonZero(diff.reshape(1)), 0);
}

// The feather's weights (cos_angle times the distance to the view's edge over the feather, at
// most 1) are those of one distance transform over the view's whole mask: the blend takes the
// transform per tile, skipping tiles far from any edge. A mask with holes, notches and edges at
// the raster's border, over several tiles and bands, against the weights computed here.
TEST(TexelSourceTest, FeatheredWeightsAreThoseOfTheWholeMasksDistance) {
  const int w = 300, h = 170;
  const double feather = 8;
  PlaneCandidates c;
  c.region = cv::Mat(h, w, CV_8UC1, cv::Scalar(255));
  cv::theRNG().state = 5;
  for (int j = 0; j < 2; ++j) {
    ProjectedImage p;
    p.resolution_cell = 10;
    p.resolution = cv::Mat(h / 10, w / 10, CV_32F, cv::Scalar(100));
    p.cos_angle = cv::Mat(h / 10, w / 10, CV_32F, cv::Scalar(j ? 0.8 : 0.5));
    p.image = cv::Mat(h, w, CV_8UC3, j ? cv::Scalar(200, 40, 90) : cv::Scalar(20, 160, 250));
    p.mask = cv::Mat(h, w, CV_8UC1, cv::Scalar(255));
    c.images.push_back(p);
  }
  // 1 sees everything but a hole across a tile corner, a notch from the top and a one-texel gap.
  cv::Mat& m = c.images[1].mask;
  cv::circle(m, {128, 64}, 11, cv::Scalar(0), cv::FILLED);
  m(cv::Rect(200, 0, 5, 40)).setTo(0);
  m.at<uchar>(120, 40) = 0;
  cv::Mat blended(h, w, CV_8UC3, cv::Scalar::all(0));
  BlendTexelSources(c, 0.5, feather, &blended);
  // Expected: 0 sees everything (its only edge is the raster's border); the weights from the
  // whole masks' distances, the raster's border counting as unseen.
  std::vector<cv::Mat> weight(2);
  for (int j = 0; j < 2; ++j) {
    cv::Mat padded, distance;
    cv::copyMakeBorder(c.images[j].mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::distanceTransform(padded, distance, cv::DIST_L2, cv::DIST_MASK_5);
    weight[j] = cv::Mat(h, w, CV_32F, cv::Scalar(0));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (c.images[j].mask.at<uchar>(y, x))
          weight[j].at<float>(y, x) =
              c.images[j].cos_angle.at<float>(y / 10, x / 10) *
              std::min(1.0f, distance.at<float>(y + 1, x + 1) / static_cast<float>(feather));
  }
  int mismatches = 0, feathered = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float w0 = weight[0].at<float>(y, x), w1 = weight[1].at<float>(y, x);
      if (w1 > 0 && w1 < 0.8f) ++feathered;
      for (int k = 0; k < 3; ++k) {
        const float v = (w0 * c.images[0].image.at<cv::Vec3b>(y, x)[k] +
                         w1 * c.images[1].image.at<cv::Vec3b>(y, x)[k]) /
                        (w0 + w1);
        if (blended.at<cv::Vec3b>(y, x)[k] != cv::saturate_cast<uchar>(v)) ++mismatches;
      }
    }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(feathered, 1000);
}

}  // namespace
}  // namespace twintex
