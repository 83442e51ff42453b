// atlas/ComposeOverlay: which candidate's photo gives each texel of a plane.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "twintex/atlas/atlas.h"

namespace twintex {
namespace {

constexpr int kCell = 4;

// A candidate that sees `seen` of a 120 x 80 plane in one flat colour (so that the texture
// shows which photo gave a texel), at `resolution` pixels per metre and `cos_angle`.
ProjectedImage Candidate(const cv::Rect& seen, float resolution, float cos_angle, uchar colour) {
  const cv::Size size(120, 80), cells(size.width / kCell, size.height / kCell);
  ProjectedImage p;
  p.image = cv::Mat(size, CV_8UC3, cv::Scalar::all(colour));
  p.mask = cv::Mat(size, CV_8UC1, cv::Scalar(0));
  p.mask(seen).setTo(255);
  p.resolution_cell = kCell;
  p.resolution = cv::Mat(cells, CV_32F, cv::Scalar(resolution));
  p.cos_angle = cv::Mat(cells, CV_32F, cv::Scalar(cos_angle));
  return p;
}

SelectOptions Composing(SelectOptions::Compose compose) {
  SelectOptions o;
  o.compose = compose;
  return o;
}
const SelectOptions kFrontal = Composing(SelectOptions::Compose::kFrontal);
const SelectOptions kBlend = Composing(SelectOptions::Compose::kBlend);

Selection Selected(std::initializer_list<size_t> candidates) {
  Selection s;
  for (size_t j : candidates) s.steps.push_back({.candidate = j});
  return s;
}

int TexelsFrom(const PlaneTexture& t, int candidate) {
  return cv::countNonZero(t.source == candidate);
}

class ComposeOverlayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    c_.region = cv::Mat(80, 120, CV_8UC1, cv::Scalar(255));
    plane_.id = 7;
  }
  Plane plane_;
  PlaneCandidates c_;
  const cv::Rect whole_{0, 0, 120, 80};
};

TEST_F(ComposeOverlayTest, OrderPutsTheFirstSelectedOnTop) {
  c_.images = {Candidate(whole_, 100, 0.6f, 50), Candidate(whole_, 100, 0.95f, 200)};
  SelectOptions o;
  o.compose = SelectOptions::Compose::kOrder;
  const PlaneTexture t = ComposeOverlay(plane_, c_, Selected({0, 1}), o);
  EXPECT_EQ(t.plane, 7);
  EXPECT_EQ(TexelsFrom(t, 0), 120 * 80);
  EXPECT_EQ(t.image.at<cv::Vec3b>(40, 60)[0], 50);
}

TEST_F(ComposeOverlayTest, FrontalTakesTheMostFrontalViewOfAsFineAResolution) {
  // Candidate 0 was selected first but sees the plane at 53 degrees; candidate 1 sees the
  // right two thirds at 18 degrees and as finely; candidate 2, not selected, sees the left
  // third frontally but at a third of the resolution.
  c_.images = {Candidate(whole_, 100, 0.6f, 50), Candidate({40, 0, 80, 80}, 100, 0.95f, 200),
               Candidate({0, 0, 40, 80}, 33, 1.0f, 120)};
  const PlaneTexture t = ComposeOverlay(plane_, c_, Selected({0, 1}), kFrontal);
  EXPECT_EQ(TexelsFrom(t, 1), 80 * 80);
  EXPECT_EQ(TexelsFrom(t, 0), 40 * 80);  // candidate 2 is below half the finest resolution
  EXPECT_EQ(TexelsFrom(t, 2), 0);
  EXPECT_EQ(t.image.at<cv::Vec3b>(40, 100)[0], 200);
  EXPECT_EQ(t.image.at<cv::Vec3b>(40, 10)[0], 50);
  EXPECT_EQ(cv::countNonZero(t.observed), 120 * 80);
  // With no resolution bound, the frontal one wins the left third.
  SelectOptions any = kFrontal;
  any.compose_min_resolution = 0;
  EXPECT_EQ(TexelsFrom(ComposeOverlay(plane_, c_, Selected({0, 1}), any), 2), 40 * 80);
}

TEST_F(ComposeOverlayTest, AnUnselectedCandidateGivesWhatItSeesBest) {
  c_.images = {Candidate(whole_, 100, 0.6f, 50), Candidate({60, 0, 60, 80}, 120, 0.9f, 200)};
  const PlaneTexture t = ComposeOverlay(plane_, c_, Selected({0}), kFrontal);
  // One selected view: the overlay is that view (selection decides what is seen).
  EXPECT_EQ(TexelsFrom(t, 0), 120 * 80);
  // Two selected (the same photo twice), the third seen finer and more frontally on the right.
  PlaneCandidates three = c_;
  three.images = {c_.images[0], c_.images[0], c_.images[1]};
  const PlaneTexture two = ComposeOverlay(plane_, three, Selected({0, 1}), kFrontal);
  EXPECT_EQ(TexelsFrom(two, 2), 60 * 80);
}

TEST_F(ComposeOverlayTest, TiesGoToTheEarlierSelected) {
  // Two views alike in resolution and angle: the first selected gives the texel, whatever the
  // candidates' order.
  c_.images = {Candidate(whole_, 100, 0.8f, 50), Candidate(whole_, 100, 0.8f, 200)};
  EXPECT_EQ(TexelsFrom(ComposeOverlay(plane_, c_, Selected({1, 0}), kFrontal), 1), 120 * 80);
  EXPECT_EQ(TexelsFrom(ComposeOverlay(plane_, c_, Selected({0, 1}), kFrontal), 0), 120 * 80);
}

TEST_F(ComposeOverlayTest, BlendIsTheCosineWeightedMeanOfTheViewsOfNearlyTheFinestResolution) {
  // Two views as fine, at 53 and 26 degrees; a third frontal one at a third of the resolution
  // takes no part (the texel is away from every view's edge, where the feather is 1).
  c_.images = {Candidate(whole_, 100, 0.6f, 50), Candidate(whole_, 100, 0.9f, 200),
               Candidate(whole_, 33, 1.0f, 120)};
  const PlaneTexture t = ComposeOverlay(plane_, c_, Selected({0, 1}), kBlend);
  const double mean = (0.6 * 50 + 0.9 * 200) / (0.6 + 0.9);  // 140
  EXPECT_NEAR(t.image.at<cv::Vec3b>(40, 60)[0], mean, 1);
  EXPECT_NEAR(t.image.at<cv::Vec3b>(40, 60)[2], mean, 1);
  // The source map names the view that weighs most; every seen texel is observed.
  EXPECT_EQ(TexelsFrom(t, 1), 120 * 80);
  EXPECT_EQ(cv::countNonZero(t.observed), 120 * 80);
  // With no resolution bound, the coarse frontal view joins the mean.
  SelectOptions any = kBlend;
  any.compose_min_resolution = 0;
  const double all = (0.6 * 50 + 0.9 * 200 + 1.0 * 120) / (0.6 + 0.9 + 1.0);  // 132
  EXPECT_NEAR(ComposeOverlay(plane_, c_, Selected({0, 1}), any).image.at<cv::Vec3b>(40, 60)[0], all,
              1);
}

TEST_F(ComposeOverlayTest, BlendUsesEveryCandidateEvenWhereOneViewIsSelected) {
  c_.images = {Candidate(whole_, 100, 1.0f, 0), Candidate({60, 0, 60, 80}, 100, 1.0f, 200)};
  const PlaneTexture t = ComposeOverlay(plane_, c_, Selected({0}), kBlend);
  EXPECT_NEAR(t.image.at<cv::Vec3b>(40, 90)[0], 100, 1);  // both, equally
  EXPECT_EQ(t.image.at<cv::Vec3b>(40, 30)[0], 0);         // the first alone
}

TEST_F(ComposeOverlayTest, BlendFeathersAViewInFromTheEdgeOfWhatItSees) {
  // A black view sees the whole plane; a white one sees the rows from 60 down, across the
  // boundary (row 64) of the bands the blend works in. Its weight rises by 1/8 a texel from
  // its edge, so there is no step of 100 grey levels at row 60.
  c_.images = {Candidate(whole_, 100, 1.0f, 0), Candidate({0, 60, 120, 20}, 100, 1.0f, 200)};
  const PlaneTexture t = ComposeOverlay(plane_, c_, Selected({0, 1}), kBlend);
  EXPECT_EQ(t.image.at<cv::Vec3b>(59, 30)[0], 0);
  for (int d = 1; d <= 8; ++d) {
    const double w = d / 8.0;
    EXPECT_NEAR(t.image.at<cv::Vec3b>(59 + d, 30)[0], 200 * w / (1 + w), 1) << "row " << 59 + d;
  }
  EXPECT_NEAR(t.image.at<cv::Vec3b>(70, 30)[0], 100, 1);
  // Without the feather, the step is whole.
  SelectOptions sharp = kBlend;
  sharp.blend_feather = 0;
  EXPECT_NEAR(ComposeOverlay(plane_, c_, Selected({0, 1}), sharp).image.at<cv::Vec3b>(60, 30)[0],
              100, 1);
}

TEST(ComposeOptionsTest, CheckRejectsOutOfRangeBounds) {
  SelectOptions o;
  EXPECT_EQ(o.Check(), "");
  o.compose_min_resolution = 1.5;
  EXPECT_NE(o.Check(), "");
  o = SelectOptions();
  o.blend_feather = -1;
  EXPECT_NE(o.Check(), "");
}

}  // namespace
}  // namespace twintex
