// stitch/stitch_guard: the stitched texture is kept only where the photos that did not give
// its texels agree with it better than with the overlay.
#include "twintex/stitch/stitch_guard.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

cv::Mat Facade(cv::Size size) {
  cv::Mat m(size, CV_8UC3);
  cv::theRNG().state = 11;
  cv::randu(m, cv::Scalar::all(30), cv::Scalar::all(230));
  cv::GaussianBlur(m, m, cv::Size(), 2.0);
  return m;
}

cv::Mat Shifted(const cv::Mat& m, double dx) {
  cv::Mat out;
  const cv::Mat T = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, 0);
  cv::warpAffine(m, out, T, m.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

PlaneTexture Texture(const cv::Mat& image, int source) {
  PlaneTexture t;
  t.image = image;
  t.region = cv::Mat(image.size(), CV_8UC1, cv::Scalar(255));
  t.observed = t.region.clone();
  t.source = cv::Mat(image.size(), CV_16S, cv::Scalar(source));
  return t;
}

class StitchGuardTest : public ::testing::Test {
 protected:
  void SetUp() override {
    truth_ = Facade({160, 120});
    // Candidate 0 gave the texels; candidate 1, which did not, sees the truth (its own
    // calibration), 30 % brighter.
    for (int k = 0; k < 2; ++k) {
      ProjectedImage p;
      p.image = k == 0 ? truth_.clone() : cv::Mat(truth_ * 1.3);
      p.mask = cv::Mat(truth_.size(), CV_8UC1, cv::Scalar(255));
      c_.images.push_back(p);
    }
    c_.region = c_.images[0].mask.clone();
  }
  cv::Mat truth_;
  PlaneCandidates c_;
};

TEST_F(StitchGuardTest, AStitchedTextureMovedOffThePhotosIsNotKept) {
  const StitchGuardResult r = GuardStitching(c_, 0, Texture(Shifted(truth_, 2.5), 0),
                                             Texture(truth_, 0), StitchGuardOptions());
  EXPECT_FALSE(r.keep_stitched);
  EXPECT_EQ(r.photos, 1);
  EXPECT_GT(r.texels, 10000u);
  EXPECT_GT(r.overlay, 0.95);
  EXPECT_LT(r.stitched, r.overlay - 0.1);
  EXPECT_EQ(r.ToJson()["kept"], "overlay");
}

TEST_F(StitchGuardTest, AStitchedTextureThatMovesOntoThePhotosIsKept) {
  const StitchGuardResult r = GuardStitching(
      c_, 0, Texture(truth_, 0), Texture(Shifted(truth_, -2.0), 0), StitchGuardOptions());
  EXPECT_TRUE(r.keep_stitched);
  EXPECT_GT(r.stitched, r.overlay + 0.1);
}

TEST_F(StitchGuardTest, APhotoIsNeverItsOwnWitness) {
  // Only the photo that gave every texel sees the plane: no evidence, the overlay stays.
  c_.images[1].mask.setTo(0);
  const StitchGuardResult r = GuardStitching(
      c_, 0, Texture(truth_, 0), Texture(Shifted(truth_, -2.0), 0), StitchGuardOptions());
  EXPECT_EQ(r.texels, 0u);
  EXPECT_FALSE(r.keep_stitched);
}

TEST_F(StitchGuardTest, OnlyTexelsBothTookFromTheSamePhotoAreCompared) {
  // A third candidate gave the overlay's left half: there the two textures differ by which
  // photo was taken, not by the stitching's warp, and the witnesses left are biased.
  c_.images.push_back(c_.images[0]);
  PlaneTexture overlay = Texture(truth_, 0);
  overlay.source(cv::Rect(0, 0, 80, 120)).setTo(2);
  const StitchGuardResult r =
      GuardStitching(c_, 0, Texture(Shifted(truth_, 2.5), 0), overlay, StitchGuardOptions());
  const StitchGuardResult whole = GuardStitching(c_, 0, Texture(Shifted(truth_, 2.5), 0),
                                                 Texture(truth_, 0), StitchGuardOptions());
  EXPECT_FALSE(r.keep_stitched);
  EXPECT_GT(r.texels, 3000u);
  // Both witnesses judge the right half only.
  EXPECT_LT(r.texels, 0.6 * whole.texels);
  EXPECT_GT(r.texels, 0.4 * whole.texels);
  EXPECT_EQ(r.photos, 2);
}

TEST_F(StitchGuardTest, MarginIsCroppedFromTheCandidates) {
  // Candidates with a 10-texel margin around the textures.
  PlaneCandidates wide;
  for (const ProjectedImage& p : c_.images) {
    ProjectedImage q = p;
    cv::copyMakeBorder(p.image, q.image, 10, 10, 10, 10, cv::BORDER_CONSTANT);
    cv::copyMakeBorder(p.mask, q.mask, 10, 10, 10, 10, cv::BORDER_CONSTANT);
    wide.images.push_back(q);
  }
  const StitchGuardResult r = GuardStitching(wide, 10, Texture(Shifted(truth_, 2.5), 0),
                                             Texture(truth_, 0), StitchGuardOptions());
  EXPECT_FALSE(r.keep_stitched);
  EXPECT_GT(r.overlay, 0.95);
}

TEST_F(StitchGuardTest, AStitchedTextureThatIsTheOverlayIsNotCompared) {
  const StitchGuardResult r =
      GuardStitching(c_, 0, Texture(truth_.clone(), 0), Texture(truth_, 0), StitchGuardOptions());
  EXPECT_FALSE(r.keep_stitched);
  EXPECT_EQ(r.texels, 0u);
  EXPECT_NE(r.reason.find("texel for texel"), std::string::npos);
  // One texel apart, the two are compared.
  cv::Mat moved = truth_.clone();
  moved.at<cv::Vec3b>(60, 80)[1] ^= 1;
  EXPECT_GT(
      GuardStitching(c_, 0, Texture(moved, 0), Texture(truth_, 0), StitchGuardOptions()).texels,
      10000u);
}

// The warped overlay takes each texel from the warped view that gave it, where that view's warp
// defines it; elsewhere the texel is unobserved; texels of other photos are the overlay's.
TEST(WarpedOverlayTest, EachTexelFromTheWarpOfTheViewThatGaveIt) {
  const int margin = 4;
  PlaneTexture overlay = Texture(cv::Mat(20, 30, CV_8UC3, cv::Scalar::all(10)), 3);
  overlay.source(cv::Rect(0, 0, 10, 20)).setTo(5);
  overlay.source(cv::Rect(10, 0, 10, 20)).setTo(7);
  const cv::Size frame(30 + 2 * margin, 20 + 2 * margin);
  std::vector<cv::Mat> images = {cv::Mat(frame, CV_8UC3, cv::Scalar::all(50)),
                                 cv::Mat(frame, CV_8UC3, cv::Scalar::all(90))};
  std::vector<cv::Mat> masks = {cv::Mat(frame, CV_8UC1, cv::Scalar(255)),
                                cv::Mat(frame, CV_8UC1, cv::Scalar(255))};
  // View 7's warp leaves its first column of texels undefined.
  masks[0].colRange(margin + 10, margin + 11).setTo(0);
  const PlaneTexture t = WarpedOverlay(overlay, margin, {7, 5}, images, masks);
  EXPECT_EQ(t.image.at<cv::Vec3b>(5, 2)[0], 90);   // given by 5 (images[1])
  EXPECT_EQ(t.image.at<cv::Vec3b>(5, 12)[0], 50);  // given by 7 (images[0])
  EXPECT_EQ(t.image.at<cv::Vec3b>(5, 25)[0], 10);  // given by 3, not selected: the overlay's
  EXPECT_EQ(cv::countNonZero(t.observed), 20 * 30 - 20);
  EXPECT_EQ(t.observed.at<uchar>(5, 10), 0);
  EXPECT_EQ(overlay.image.at<cv::Vec3b>(5, 2)[0], 10);  // the overlay itself is left alone
}

TEST_F(StitchGuardTest, WarpsThatMoveOffThePhotosAreNotComposed) {
  // One selected view (candidate 0) gave every texel; its warp moved it 2.5 texels.
  const PlaneTexture overlay = Texture(truth_, 0);
  const cv::Mat mask(truth_.size(), CV_8UC1, cv::Scalar(255));
  const StitchGuardResult off =
      GuardWarps(c_, 0, overlay, {0}, {Shifted(truth_, 2.5)}, {mask}, StitchGuardOptions());
  EXPECT_FALSE(off.keep_stitched);
  EXPECT_GT(off.texels, 10000u);
  EXPECT_LT(off.stitched, off.overlay - 0.1);
  EXPECT_NE(off.reason.find("do not agree"), std::string::npos);
  // Warps that move the overlay onto the photos are composed.
  const StitchGuardResult on = GuardWarps(c_, 0, Texture(Shifted(truth_, -2.0), 0), {0}, {truth_},
                                          {mask}, StitchGuardOptions());
  EXPECT_TRUE(on.keep_stitched);
  // Within the slack of the overlay, they are composed: the final guard decides.
  StitchGuardOptions loose;
  loose.warp_slack = 1.5;
  EXPECT_TRUE(GuardWarps(c_, 0, overlay, {0}, {Shifted(truth_, 2.5)}, {mask}, loose).keep_stitched);
}

// The guard's correlations are the local ZNCC of each texel's window, summed directly: a witness
// with holes in its view, windows cut by the texture's border and by the holes.
TEST_F(StitchGuardTest, CorrelationsAreThoseOfEachWindowSummedWhole) {
  cv::Mat holes(truth_.size(), CV_8UC1);
  cv::theRNG().state = 5;
  cv::randu(holes, 0, 100);
  c_.images[1].mask = holes >= 30;
  c_.images[1].mask(cv::Rect(20, 30, 40, 25)).setTo(0);
  const cv::Mat stitched = Shifted(truth_, 1.5);
  StitchGuardOptions o;
  o.window = 7;
  const StitchGuardResult r = GuardStitching(c_, 0, Texture(stitched, 0), Texture(truth_, 0), o);
  // The same by brute force, in double.
  cv::Mat lc, ls, lo;
  cv::cvtColor(c_.images[1].image, lc, cv::COLOR_BGR2GRAY);
  cv::cvtColor(stitched, ls, cv::COLOR_BGR2GRAY);
  cv::cvtColor(truth_, lo, cv::COLOR_BGR2GRAY);
  const cv::Mat& valid = c_.images[1].mask;
  const int reach = o.window / 2;
  double sum_s = 0, sum_o = 0;
  size_t count = 0;
  for (int y = 0; y < valid.rows; ++y)
    for (int x = 0; x < valid.cols; ++x) {
      if (!valid.at<uchar>(y, x)) continue;
      double n = 0, c = 0, cc = 0, s[2] = {}, ss[2] = {}, sc[2] = {};
      for (int v = std::max(0, y - reach); v <= std::min(valid.rows - 1, y + reach); ++v)
        for (int u = std::max(0, x - reach); u <= std::min(valid.cols - 1, x + reach); ++u) {
          if (!valid.at<uchar>(v, u)) continue;
          const double a = lc.at<uchar>(v, u);
          const double t[2] = {double(ls.at<uchar>(v, u)), double(lo.at<uchar>(v, u))};
          n += 1, c += a, cc += a * a;
          for (int k = 0; k < 2; ++k) s[k] += t[k], ss[k] += t[k] * t[k], sc[k] += t[k] * a;
        }
      const double mc = c / n, vc = cc / n - mc * mc;
      if (n < 0.5 * o.window * o.window || vc < 4) continue;
      double ncc[2];
      for (int k = 0; k < 2; ++k) {
        const double mt = s[k] / n, vt = ss[k] / n - mt * mt, cov = sc[k] / n - mt * mc;
        ncc[k] = cov / std::sqrt(std::max(vt, 1e-6) * std::max(vc, 1e-6));
      }
      sum_s += ncc[0], sum_o += ncc[1], ++count;
    }
  ASSERT_GT(count, 5000u);
  EXPECT_EQ(r.texels, count);
  EXPECT_NEAR(r.stitched, sum_s / count, 1e-5);
  EXPECT_NEAR(r.overlay, sum_o / count, 1e-5);
}

}  // namespace
}  // namespace twintex
