// views/grazing_fill: what no selected view gave, taken from the best-resolving candidate.
#include "twintex/views/grazing_fill.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

cv::Mat Facade(cv::Size size, int seed) {
  cv::Mat m(size, CV_8UC3);
  cv::theRNG().state = seed;
  cv::randu(m, cv::Scalar::all(40), cv::Scalar::all(220));
  cv::GaussianBlur(m, m, cv::Size(), 1.5);
  return m;
}

ProjectedImage Candidate(const cv::Mat& truth, const cv::Rect& seen, const cv::Rect& grazing,
                         float resolution, double gain) {
  ProjectedImage p;
  truth.convertTo(p.image, CV_8UC3, gain);
  p.mask = cv::Mat(truth.size(), CV_8UC1, cv::Scalar(0));
  p.mask(seen).setTo(255);
  p.grazing = p.mask.clone();
  p.grazing(grazing).setTo(255);
  p.resolution_cell = 4;
  p.resolution =
      cv::Mat((truth.rows + 3) / 4, (truth.cols + 3) / 4, CV_32F, cv::Scalar(resolution));
  return p;
}

// A plane all inside its region, and its texture with nothing observed yet.
PlaneCandidates WholePlane(cv::Size size) {
  PlaneCandidates c;
  c.region = cv::Mat(size, CV_8UC1, cv::Scalar(255));
  return c;
}

PlaneTexture Unobserved(const PlaneCandidates& c) {
  PlaneTexture t;
  t.region = c.region.clone();
  t.image = cv::Mat(c.region.size(), CV_8UC3, cv::Scalar::all(0));
  t.observed = cv::Mat(c.region.size(), CV_8UC1, cv::Scalar(0));
  return t;
}

TEST(GrazingFillTest, UnseenTexelsComeFromTheBestResolvingCandidateAtTheTexturesColours) {
  const cv::Size size(120, 80);
  const cv::Mat truth = Facade(size, 3);
  PlaneCandidates c = WholePlane(size);
  // The selected view saw the left half; two others see the right part at grazing angles,
  // the second more finely but 20 % darker (another exposure).
  c.images.push_back(Candidate(truth, {0, 0, 60, 80}, {0, 0, 60, 80}, 100, 1.0));
  c.images.push_back(Candidate(truth, {0, 0, 0, 0}, {40, 0, 80, 80}, 50, 1.0));
  c.images.push_back(Candidate(truth, {0, 0, 0, 0}, {40, 0, 70, 80}, 80, 0.8));
  PlaneTexture t = Unobserved(c);
  t.observed = c.images[0].mask.clone();
  truth.copyTo(t.image, t.observed);
  t.source = cv::Mat(size, CV_16S, cv::Scalar(-1));
  t.source.setTo(0, t.observed);

  const GrazingFillReport r = FillFromGrazingViews(&t, c, 0);
  EXPECT_NEAR(r.filled_fraction, 0.5, 1e-9);
  EXPECT_EQ(r.photos, 2);
  EXPECT_EQ(cv::countNonZero(t.observed), size.area());
  // Texels 60..109 from the finer candidate 2, 110..119 from candidate 1 (only it sees them).
  EXPECT_EQ(t.source.at<int16_t>(10, 70), 2);
  EXPECT_EQ(t.source.at<int16_t>(10, 115), 1);
  EXPECT_EQ(t.source.at<int16_t>(10, 30), 0);
  // Candidate 2's gain was matched on the texels it shares with the texture: the fill is the
  // truth again, within rounding.
  cv::Mat diff;
  cv::absdiff(t.image(cv::Rect(60, 0, 60, 80)), truth(cv::Rect(60, 0, 60, 80)), diff);
  EXPECT_LT(cv::mean(diff)[0], 2.0);
}

TEST(GrazingFillTest, OccludedTexelsAreNotTakenAndAFullTextureIsLeftAlone) {
  const cv::Size size(64, 64);
  const cv::Mat truth = Facade(size, 5);
  PlaneCandidates c = WholePlane(size);
  c.images.push_back(Candidate(truth, {0, 0, 0, 0}, {0, 0, 64, 64}, 10, 1.0));
  c.images[0].occluded = cv::Mat(size, CV_8UC1, cv::Scalar(0));
  c.images[0].occluded(cv::Rect(0, 0, 32, 64)).setTo(255);
  PlaneTexture t = Unobserved(c);
  const GrazingFillReport r = FillFromGrazingViews(&t, c, 0);
  EXPECT_NEAR(r.filled_fraction, 0.5, 1e-9);
  EXPECT_EQ(cv::countNonZero(t.observed(cv::Rect(0, 0, 32, 64))), 0);

  t.observed.setTo(255);
  const cv::Mat before = t.image.clone();
  EXPECT_EQ(FillFromGrazingViews(&t, c, 0).filled_fraction, 0);
  EXPECT_EQ(cv::norm(before, t.image, cv::NORM_INF), 0);
}

}  // namespace
}  // namespace twintex
