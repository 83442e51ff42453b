#include "twintex/stitch/edge_registration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace twintex {
namespace {

// A wall (the rectangle B_i) with rows of windows whose tops run parallel to B_i's top edge
// 10 px below it, rendered after the motion S (photo = S(truth)), 4x supersampled.
struct Facade {
  cv::Mat gray;
  std::vector<BoundaryEdge> boundary;
  Rigid2 S;
};

Facade MakeFacade(double angle_deg, const Eigen::Vector2d& shift) {
  Facade f;
  const double a = angle_deg * M_PI / 180;
  const Eigen::Vector2d c(200, 150);
  f.S.R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  f.S.t = c - f.S.R * c + shift;
  const std::vector<Eigen::Vector2d> corners = {{60, 50}, {340, 50}, {340, 250}, {60, 250}};
  f.boundary = BoundaryEdges({corners});
  const int ss = 4;
  cv::Mat big(300 * ss, 400 * ss, CV_8UC1, cv::Scalar(90));
  auto fill = [&](const std::vector<Eigen::Vector2d>& poly, int value) {
    std::vector<cv::Point> pts;
    for (const auto& q : poly) {
      const Eigen::Vector2d p = f.S(q) * ss;
      pts.emplace_back(int(std::lround(p.x())), int(std::lround(p.y())));
    }
    cv::fillPoly(big, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(value));
  };
  fill(corners, 180);
  for (double y = 60; y < 240; y += 45)
    for (double x = 75; x < 330; x += 45)
      fill({{x, y}, {x + 25, y}, {x + 25, y + 30}, {x, y + 30}}, 30);
  cv::resize(big, f.gray, cv::Size(400, 300), 0, 0, cv::INTER_AREA);
  return f;
}

double CornerError(const Facade& f, const Rigid2& T) {
  double worst = 0;
  for (const BoundaryEdge& e : f.boundary)
    worst = std::max(worst, (T(f.S(e.segment.a)) - e.segment.a).norm());
  return worst;
}

TEST(EdgeRegistrationTest, RecoversAKnownMotionDespiteParallelWindowLines) {
  const Facade f = MakeFacade(0.3, {4, -3});
  const cv::Mat all(f.gray.size(), CV_8UC1, cv::Scalar(255));
  EdgeRegistrationOptions o;
  o.max_shift = 15;  // the image must hold B_i's search window
  const EdgeRegistration r = RegisterToBoundaryEdges(f.gray, all, all, f.boundary, o);
  ASSERT_TRUE(r.determined);
  EXPECT_EQ(r.dof, 3);
  EXPECT_GT(r.score, r.score_identity);
  EXPECT_LT(CornerError(f, r.transform), 0.5);
  EXPECT_GT(CornerError(f, Rigid2{}), 4.5);  // what no registration leaves
}

TEST(EdgeRegistrationTest, OneVisibleDirectionDeterminesOnlyTheShiftAcrossIt) {
  const Facade f = MakeFacade(0, {0, 5});
  const cv::Mat all(f.gray.size(), CV_8UC1, cv::Scalar(255));
  // The plane is seen only in a band around its top edge: the vertical edges are occluded.
  cv::Mat visible(f.gray.size(), CV_8UC1, cv::Scalar(0));
  visible(cv::Rect(120, 45, 160, 30)).setTo(255);
  EdgeRegistrationOptions o;
  o.max_shift = 15;
  o.single_edge_max_shift = 15;  // one edge may move it (the default holds 5 px: next test)
  const EdgeRegistration r = RegisterToBoundaryEdges(f.gray, all, visible, f.boundary, o);
  ASSERT_TRUE(r.determined);
  EXPECT_EQ(r.dof, 1);
  EXPECT_NEAR(r.transform.t.y(), -5, 0.3);
  EXPECT_NEAR(r.transform.t.x(), 0, 1e-9);
  EXPECT_FALSE(r.single_edge_held);
  o.single_edge_max_shift = EdgeRegistrationOptions().single_edge_max_shift;
  const EdgeRegistration held = RegisterToBoundaryEdges(f.gray, all, visible, f.boundary, o);
  EXPECT_TRUE(held.single_edge_held);
  EXPECT_TRUE(held.transform.t.isZero());
}

// The failure that single_edge_max_shift prevents: the wall goes on above B_i's top edge (an
// upper storey set back, the same colour), so that edge has no contrast, and a bright band runs
// 8 px below it. Seen only there, the one edge takes the band's edge for itself.
TEST(EdgeRegistrationTest, OneEdgeDoesNotJumpToABandParallelToIt) {
  cv::Mat gray(300, 400, CV_8UC1, cv::Scalar(180));
  gray.rowRange(58, 66).setTo(240);
  const std::vector<Eigen::Vector2d> corners = {{60, 50}, {340, 50}, {340, 250}, {60, 250}};
  const auto boundary = BoundaryEdges({corners});
  const cv::Mat all(gray.size(), CV_8UC1, cv::Scalar(255));
  cv::Mat visible(gray.size(), CV_8UC1, cv::Scalar(0));
  visible(cv::Rect(120, 45, 160, 30)).setTo(255);
  EdgeRegistrationOptions o;
  o.max_shift = 15;
  o.single_edge_max_shift = 15;
  const EdgeRegistration jumped = RegisterToBoundaryEdges(gray, all, visible, boundary, o);
  ASSERT_TRUE(jumped.determined);
  EXPECT_GT(std::abs(jumped.transform.t.y()), 6);  // the band's edge, 8 px away
  o.single_edge_max_shift = EdgeRegistrationOptions().single_edge_max_shift;
  const EdgeRegistration held = RegisterToBoundaryEdges(gray, all, visible, boundary, o);
  EXPECT_TRUE(held.single_edge_held);
  EXPECT_TRUE(held.transform.t.isZero());
  EXPECT_NEAR(held.held.t.y(), jumped.transform.t.y(), 1e-9);  // what it did not take
}

TEST(EdgeRegistrationTest, TooLittleOfTheBoundaryInsideThePhotoIsNotDetermined) {
  const Facade f = MakeFacade(0, {0, 0});
  cv::Mat inside(f.gray.size(), CV_8UC1, cv::Scalar(0));
  inside(cv::Rect(150, 100, 100, 100)).setTo(255);  // a crop of the wall without its edges
  const EdgeRegistration r =
      RegisterToBoundaryEdges(f.gray, inside, inside, f.boundary, EdgeRegistrationOptions{});
  EXPECT_FALSE(r.determined);
  EXPECT_TRUE(r.transform.t.isZero());
}

// The magnitude over a part of the image is the whole image's there, to the bit: inside, along
// the image's borders, and across the bands it is made in.
TEST(EdgeMagnitudeTest, APartIsTheWholeImagesMagnitudeThere) {
  cv::Mat gray(400, 300, CV_8UC1);
  cv::theRNG().state = 3;
  cv::randu(gray, 0, 256);
  cv::GaussianBlur(gray, gray, cv::Size(0, 0), 1.5);
  const EdgeGradient whole = ComputeEdgeGradient(gray);
  cv::Mat magnitude;
  cv::magnitude(whole.gx, whole.gy, magnitude);
  for (const cv::Rect& rect : {cv::Rect(0, 0, 300, 400), cv::Rect(17, 9, 201, 350),
                               cv::Rect(250, 300, 50, 100), cv::Rect(5, 130, 2, 3)}) {
    const cv::Mat part = EdgeMagnitude(gray, rect);
    ASSERT_EQ(part.size(), rect.size());
    EXPECT_EQ(cv::norm(part, magnitude(rect), cv::NORM_INF), 0.0) << rect;
  }
}

// The mean magnitude made a block of rows at a time is the whole image's, to the bit: the
// registration's score scale must not depend on how the gradient was made.
TEST(EdgeMagnitudeTest, TheMeanOverAMaskIsTheWholeImagesToTheBit) {
  cv::Mat gray(1100, 230, CV_8UC1), inside(gray.size(), CV_8UC1, cv::Scalar(0));
  cv::theRNG().state = 5;
  cv::randu(gray, 0, 256);
  cv::circle(inside, cv::Point(100, 600), 420, cv::Scalar(255), cv::FILLED);
  EXPECT_EQ(MeanEdgeMagnitude(gray, inside), ComputeEdgeGradient(gray, inside).mean);
  EXPECT_NE(MeanEdgeMagnitude(gray, inside), MeanEdgeMagnitude(gray, cv::Mat()));
}

// Registering a projection makes its gradient only in windows along B_i; the motion, scores and
// contrasts are those found on the whole gradient, to the bit, also for motions at the edge of
// the search (the windows must hold every lookup the search makes).
TEST(EdgeRegistrationTest, TheGradientAlongTheBoundaryAloneGivesTheWholeGradientsResult) {
  for (const auto& [angle, shift] : std::vector<std::pair<double, Eigen::Vector2d>>{
           {0.3, {4, -3}}, {-0.9, {14, 13}}, {1.1, {-15, 2}}}) {
    const Facade f = MakeFacade(angle, shift);
    cv::Mat inside(f.gray.size(), CV_8UC1, cv::Scalar(0));
    inside(cv::Rect(2, 3, 390, 294)).setTo(255);
    EdgeRegistrationOptions o;
    o.max_shift = 15;
    const EdgeRegistration windows = RegisterToBoundaryEdges(f.gray, inside, inside, f.boundary, o);
    const EdgeRegistration whole =
        RegisterToBoundaryEdges(ComputeEdgeGradient(f.gray, inside), inside, inside, f.boundary, o);
    ASSERT_TRUE(whole.determined) << angle;
    EXPECT_EQ(windows.determined, whole.determined);
    EXPECT_EQ(windows.samples, whole.samples);
    EXPECT_EQ(windows.transform.t, whole.transform.t) << angle;
    EXPECT_EQ(windows.transform.R, whole.transform.R) << angle;
    EXPECT_EQ(windows.score, whole.score);
    EXPECT_EQ(windows.score_identity, whole.score_identity);
    EXPECT_EQ(windows.contrast, whole.contrast);
  }
}

}  // namespace
}  // namespace twintex
