#include "twintex/views/occluders.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

constexpr int kW = 320, kH = 192;

// A facade of 320 x 192 texels: beige wall, a grid of dark windows 4 x 4 cells large (at 2 cm
// texels, 64 cm: small windows), seen by `n` candidates with exposures around 1.
cv::Mat Facade(double exposure, bool windows = true) {
  cv::Mat f(kH, kW, CV_8UC3, cv::Scalar(140, 170, 200));
  for (int y = 16; windows && y < kH; y += 64)
    for (int x = 16; x < kW; x += 64) f(cv::Rect(x, y, 32, 32)).setTo(cv::Scalar(90, 50, 40));
  f.convertTo(f, CV_8UC3, exposure);
  return f;
}

PlaneCandidates Candidates(int n, bool windows = true) {
  PlaneCandidates c;
  c.raster.width = kW;
  c.raster.height = kH;
  c.region = cv::Mat(kH, kW, CV_8UC1, cv::Scalar(255));
  for (int i = 0; i < n; ++i) {
    ProjectedImage p;
    p.name = "view" + std::to_string(i);
    p.image = Facade(0.85 + 0.06 * i, windows);
    p.mask = c.region.clone();
    c.images.push_back(p);
  }
  return c;
}

// A green occluder (a tree's crown, 80 texels across) centred at column x in candidate i.
void AddTree(PlaneCandidates* c, size_t i, int x) {
  cv::circle(c->images[i].image, cv::Point(x, kH / 2), 40, cv::Scalar(40, 120, 50), cv::FILLED);
}

TEST(OccludersTest, ATreeSeenByOneViewLeavesItsMaskAndNothingElseDoes) {
  PlaneCandidates c = Candidates(5);
  AddTree(&c, 1, 80);
  AddTree(&c, 3, 240);
  const OccluderReport r = MaskOccluders(&c, OccluderOptions());
  EXPECT_GT(r.cells, 200u);
  for (size_t i = 0; i < c.images.size(); ++i) {
    const cv::Mat& m = c.images[i].mask;
    if (i == 1 || i == 3) {
      const int x = i == 1 ? 80 : 240;
      EXPECT_EQ(m.at<uchar>(kH / 2, x), 0) << i;  // the crown's centre is gone
      EXPECT_EQ(c.images[i].occluded.at<uchar>(kH / 2, x), 255) << i;
      EXPECT_EQ(m.at<uchar>(kH / 2, i == 1 ? 240 : 80), 255) << i;  // the rest is kept
      // Most of the crown is gone. What stays: where it hides a window (as dark as the crown:
      // within the threshold), and parts of its outline that the opening cut (thinner than
      // min_cells), less the half cell the removal grows by.
      cv::Mat crown(kH, kW, CV_8UC1, cv::Scalar(0));
      cv::circle(crown, cv::Point(x, kH / 2), 40, cv::Scalar(255), cv::FILLED);
      EXPECT_LT(cv::countNonZero(crown & m), 0.3 * cv::countNonZero(crown)) << i;
      // And not much more than it (a cell's growth around it).
      EXPECT_LT(cv::countNonZero(c.images[i].occluded), 3 * cv::countNonZero(crown)) << i;
    } else {
      // Exposures 0.85 to 1.09 are not occluders.
      EXPECT_EQ(cv::countNonZero(m), kW * kH) << i;
    }
  }
  EXPECT_GT(r.removed_fraction, 0.01);
  EXPECT_LT(r.removed_fraction, 0.1);
}

TEST(OccludersTest, WhereNoOtherViewSeesTheTexelTheOccluderStays) {
  PlaneCandidates c = Candidates(5);
  AddTree(&c, 1, 80);
  // Only candidate 1 sees the left half: the tree there is all there is.
  for (size_t i = 0; i < c.images.size(); ++i)
    if (i != 1) c.images[i].mask(cv::Rect(0, 0, kW / 2, kH)).setTo(0);
  MaskOccluders(&c, OccluderOptions());
  EXPECT_EQ(c.images[1].mask.at<uchar>(kH / 2, 80), 255);
}

TEST(OccludersTest, NoConsensusWithoutEnoughAgreeingViews) {
  PlaneCandidates c = Candidates(4, false);
  AddTree(&c, 0, 80);
  AddTree(&c, 1, 80);  // two of four see the tree there: no majority either way
  const OccluderReport r = MaskOccluders(&c, OccluderOptions());
  for (const auto& p : c.images) EXPECT_EQ(p.mask.at<uchar>(kH / 2, 80), 255);
  EXPECT_EQ(r.removed_fraction, 0.0);
  // Disabled: nothing changes.
  PlaneCandidates d = Candidates(5);
  AddTree(&d, 1, 80);
  OccluderOptions off;
  off.enabled = false;
  MaskOccluders(&d, off);
  EXPECT_EQ(cv::countNonZero(d.images[1].mask), kW * kH);
}

TEST(OccludersTest, MisregistrationAlongEdgesIsNotAnOccluder) {
  // Candidate 2 is shifted by 6 texels (a calibration error): its windows' edges disagree
  // with the others along thin strips, which the opening removes.
  PlaneCandidates c = Candidates(5);
  cv::Mat shifted;
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 6, 0, 1, 0);
  cv::warpAffine(c.images[2].image, shifted, M, c.images[2].image.size(), cv::INTER_NEAREST,
                 cv::BORDER_REPLICATE);
  c.images[2].image = shifted;
  MaskOccluders(&c, OccluderOptions());
  EXPECT_EQ(cv::countNonZero(c.images[2].mask), kW * kH);
}

TEST(OccludersTest, OfTwoViewsTheOneThroughATreeLosesTheTree) {
  // A wall only two photos see, one of them through a tree: no majority can decide, the colour
  // of the rest of the wall does. Whichever view is selected first, the texture has no foliage.
  for (size_t tree_in : {0u, 1u}) {
    PlaneCandidates c = Candidates(2);
    AddTree(&c, tree_in, 120);
    const OccluderReport r = MaskOccluders(&c, OccluderOptions());
    EXPECT_GT(r.pair_cells, 50u);
    const ProjectedImage& through = c.images[tree_in];
    EXPECT_EQ(through.mask.at<uchar>(kH / 2, 120), 0);
    EXPECT_EQ(c.images[1 - tree_in].mask.at<uchar>(kH / 2, 120), 255);
    cv::Mat composite(kH, kW, CV_8UC3, cv::Scalar::all(0));
    c.images[1 - tree_in].image.copyTo(composite, c.images[1 - tree_in].mask);
    through.image.copyTo(composite, through.mask);  // the tree view on top
    cv::Mat green;
    cv::inRange(composite, cv::Scalar(30, 110, 40), cv::Scalar(50, 130, 60), green);
    cv::Mat crown(kH, kW, CV_8UC1, cv::Scalar(0));
    cv::circle(crown, cv::Point(120, kH / 2), 40, cv::Scalar(255), cv::FILLED);
    EXPECT_LT(cv::countNonZero(green), 0.05 * cv::countNonZero(crown)) << tree_in;
    // The rest of the wall stays with both views.
    EXPECT_EQ(through.mask.at<uchar>(kH / 2, 280), 255);
  }
}

TEST(OccludersTest, TwoViewsThatAgreeKeepEverything) {
  PlaneCandidates c = Candidates(2);
  const OccluderReport r = MaskOccluders(&c, OccluderOptions());
  EXPECT_EQ(r.pair_cells, 0u);
  for (const auto& p : c.images) EXPECT_EQ(cv::countNonZero(p.mask), kW * kH);
}

TEST(OccludersTest, OptionsAreChecked) {
  OccluderOptions o;
  EXPECT_TRUE(o.Check().empty());
  o.cell = 0;
  EXPECT_FALSE(o.Check().empty());
  o = OccluderOptions();
  o.threshold = 0;
  EXPECT_FALSE(o.Check().empty());
  o = OccluderOptions();
  o.min_agreeing = 1;
  EXPECT_FALSE(o.Check().empty());
}

}  // namespace
}  // namespace twintex
