#include "twintex/inpaint/inpaint.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "test_util.h"
#include "twintex/eval/image_metrics.h"
#include "twintex/eval/inpaint_metrics.h"
#include "twintex/inpaint/patch_offsets.h"

namespace twintex {
namespace {

using test::LatticeFacade;

TEST(PatchOffsetsTest, FindsTheFacadeRepetitions) {
  const cv::Mat img = LatticeFacade(320, 280);
  const cv::Mat known(img.size(), CV_8UC1, cv::Scalar(255));
  const std::vector<cv::Point> offsets = DominantOffsets(img, known, PatchOffsetOptions{});
  ASSERT_GE(offsets.size(), 2u);
  // The strongest offsets are lattice vectors (multiples of 40 across, 56 down), within 1 px.
  int lattice = 0;
  for (size_t k = 0; k < 4 && k < offsets.size(); ++k) {
    const int ex = std::abs(offsets[k].x) % 40, ey = std::abs(offsets[k].y) % 56;
    lattice += (std::min(ex, 40 - ex) <= 1 && std::min(ey, 56 - ey) <= 1);
  }
  EXPECT_GE(lattice, 3);
}

TEST(PatchOffsetsTest, PrincipalDirectionsAndLattice) {
  const std::vector<double> d = PrincipalDirections({0.01, M_PI / 2, 3.13, 1.0}, {10, 6, 5, 1});
  ASSERT_EQ(d.size(), 2u);
  EXPECT_NEAR(std::min(d[0], M_PI - d[0]), 0, 0.03);
  EXPECT_NEAR(d[1], M_PI / 2, 0.03);
  const auto l = LatticeOffsets({{40, 0}, {0, 56}}, d, 1);
  EXPECT_NE(std::find(l.begin(), l.end(), cv::Point(40, 56)), l.end());
  EXPECT_NE(std::find(l.begin(), l.end(), cv::Point(-40, 56)), l.end());
  EXPECT_EQ(l.size(), 8u);  // 3 x 3 combinations less (0, 0)
}

TEST(PatchOffsetsTest, TheSecondDirectionIsTheVerticalsRatherThanStrongerDiagonals) {
  // A tilted facade (4 degrees) with arches: their diagonals (149) outweigh its verticals (94).
  const double deg = M_PI / 180;
  const std::vector<double> d =
      PrincipalDirections({4.2 * deg, 149.2 * deg, 94.2 * deg}, {10, 6, 4});
  ASSERT_EQ(d.size(), 2u);
  EXPECT_NEAR(d[1], 94.5 * deg, 1.5 * deg);
  // Without lines 60 degrees or more from the first, the strongest 30 degrees or more.
  const std::vector<double> e = PrincipalDirections({0.2 * deg, 40.2 * deg}, {10, 6});
  ASSERT_EQ(e.size(), 2u);
  EXPECT_NEAR(e[1], 40.5 * deg, 1.5 * deg);
}

class InpaintBackendTest : public ::testing::TestWithParam<std::string> {};

TEST_P(InpaintBackendTest, FillsTheHoleAndKeepsTheRest) {
  const cv::Mat img = LatticeFacade(240, 200);
  cv::Mat known(img.size(), CV_8UC1, cv::Scalar(255));
  known(cv::Rect(70, 50, 90, 80)).setTo(0);
  cv::Mat fill(img.size(), CV_8UC1, cv::Scalar(255));
  fill(cv::Rect(0, 0, 240, 60)).setTo(0);  // the hole's top part is not to be filled
  cv::Mat input = img.clone();
  input.setTo(cv::Scalar(0, 0, 255), known == 0);
  InpaintOptions o;
  o.backend = ParseInpaintBackend(GetParam());
  const InpaintResult r = Inpaint(input, known, o, {}, fill);
  cv::Mat diff;
  cv::absdiff(r.image, input, diff);
  cv::Mat changed;
  cv::transform(diff, changed, cv::Matx13f(1, 1, 1));
  const cv::Mat hole = (known == 0) & (fill != 0);
  EXPECT_EQ(cv::countNonZero((changed > 0) & (hole == 0)), 0);  // nothing outside the hole moved
  // No red left in the hole.
  cv::Mat red;
  cv::inRange(r.image, cv::Scalar(0, 0, 250), cv::Scalar(5, 5, 255), red);
  EXPECT_EQ(cv::countNonZero(red & hole), 0);
  EXPECT_EQ(cv::countNonZero(red & (known == 0) & (fill == 0)), 90 * 10);  // left as given
}

INSTANTIATE_TEST_SUITE_P(Backends, InpaintBackendTest,
                         ::testing::Values("structure", "telea", "shiftmap"));

TEST(StructureInpaintTest, RepeatsTheLatticeWhereDiffusionBlurs) {
  const cv::Mat truth = LatticeFacade(320, 280);
  cv::Mat known(truth.size(), CV_8UC1, cv::Scalar(255));
  known(cv::Rect(100, 80, 120, 120)).setTo(0);
  InpaintOptions o;
  const std::vector<double> directions = DetectLineDirections(truth, known);
  ASSERT_EQ(directions.size(), 2u);
  const InpaintResult s = Inpaint(truth, known, o, directions);
  o.backend = InpaintBackend::kTelea;
  const InpaintResult t = Inpaint(truth, known, o);
  const InpaintMetrics ms = MeasureInpainting(s.image, truth, known == 0);
  const InpaintMetrics mt = MeasureInpainting(t.image, truth, known == 0);
  EXPECT_GT(ms.psnr, 28);  // the windows come back where they were
  EXPECT_GT(ms.psnr, mt.psnr + 6);
  EXPECT_GT(ms.structure, 0.9);
  EXPECT_GT(ms.structure, mt.structure + 0.2);
  EXPECT_GT(ms.sharpness, 0.8);
  EXPECT_LT(ms.sharpness, 1.2);
  EXPECT_LT(mt.sharpness, ms.sharpness - 0.15);  // diffusion: smoother
}

TEST(InpaintMetricsTest, IdenticalIsPerfectAndBlurIsNotSharp) {
  const cv::Mat truth = LatticeFacade(160, 160);
  cv::Mat hole(truth.size(), CV_8UC1, cv::Scalar(0));
  hole(cv::Rect(32, 32, 96, 96)).setTo(255);
  size_t cells = 0;
  EXPECT_NEAR(HogStructureSimilarity(truth, truth, hole, 0.75, &cells), 1.0, 1e-12);
  EXPECT_EQ(cells, 36u);
  EXPECT_NEAR(SharpnessRatio(truth, truth, hole), 1.0, 1e-12);
  cv::Mat blurred;
  cv::GaussianBlur(truth, blurred, cv::Size(0, 0), 4);
  EXPECT_LT(SharpnessRatio(blurred, truth, hole), 0.75);
  const cv::Mat flat(truth.size(), CV_8UC3, cv::Scalar(150, 170, 190));
  EXPECT_LT(HogStructureSimilarity(flat, truth, hole), 0.2);
}

TEST(InpaintOptionsTest, RejectsAnUnknownBackend) {
  InpaintOptions o;
  EXPECT_TRUE(o.Check().empty());
  try {
    ParseInpaintBackend("magic");
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("magic"), std::string::npos);
  }
}

// The masks handed down the inpainting chain are the caller's own where they already are what
// is asked (a large plane's inpainting held three copies of each), and correct where not.
TEST(StructureInpaintTest, MasksAreSharedWhereTheyAreAlreadyBinaryAndDisjoint) {
  cv::Mat known(40, 60, CV_8UC1, cv::Scalar(0)), fill(40, 60, CV_8UC1, cv::Scalar(0));
  known(cv::Rect(0, 0, 30, 40)).setTo(255);
  fill(cv::Rect(35, 10, 10, 10)).setTo(255);
  EXPECT_EQ(BinaryMask(known).data, known.data);
  EXPECT_EQ(HoleMask(known, fill).data, fill.data);
  const cv::Mat ones = known / 255;  // non-zero, not 255
  const cv::Mat binary = BinaryMask(ones);
  EXPECT_NE(binary.data, ones.data);
  EXPECT_EQ(cv::norm(binary, known, cv::NORM_INF), 0);
  cv::Mat overlapping = fill.clone();
  overlapping(cv::Rect(20, 0, 20, 5)).setTo(255);  // partly known: not to fill there
  const cv::Mat hole = HoleMask(known, overlapping);
  EXPECT_NE(hole.data, overlapping.data);
  EXPECT_EQ(cv::countNonZero(hole & known), 0);
  EXPECT_EQ(cv::countNonZero(hole), 100 + 10 * 5);
  EXPECT_EQ(cv::norm(HoleMask(known, cv::Mat()), known == 0, cv::NORM_INF), 0);
}

}  // namespace
}  // namespace twintex
