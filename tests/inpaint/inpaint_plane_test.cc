#include "twintex/inpaint/inpaint_plane.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "test_util.h"
#include "twintex/eval/inpaint_metrics.h"

namespace twintex {
namespace {

using test::LatticeFacade;

TEST(HoleCropTest, ASmallHoleGetsItsSurroundingsAndALargeOneTheWholeTexture) {
  const cv::Size size(1600, 1200);
  cv::Mat hole(size, CV_8UC1, cv::Scalar(0));
  // Slivers along the wall's foot, as where the ground hides it.
  hole(cv::Rect(300, 1190, 200, 6)).setTo(255);
  hole(cv::Rect(900, 1192, 150, 8)).setTo(255);
  const cv::Mat known = hole == 0;
  const std::optional<cv::Rect> crop = HoleCrop(hole, known, 128);
  ASSERT_TRUE(crop);
  EXPECT_EQ(*crop, cv::Rect(300 - 128, 1190 - 128, 750 + 256, 1200 - 1190 + 128));
  // A hole in two far corners: their box is most of the texture.
  cv::Mat corners(size, CV_8UC1, cv::Scalar(0));
  corners(cv::Rect(10, 10, 20, 20)).setTo(255);
  corners(cv::Rect(1500, 1100, 20, 20)).setTo(255);
  EXPECT_FALSE(HoleCrop(corners, corners == 0, 128));
  // Around the hole, too little that a photo saw.
  cv::Mat unseen(size, CV_8UC1, cv::Scalar(0));
  unseen(cv::Rect(300, 1190, 200, 6)).setTo(255);
  cv::Mat little(size, CV_8UC1, cv::Scalar(0));
  little(cv::Rect(0, 0, 800, 600)).setTo(255);
  EXPECT_FALSE(HoleCrop(unseen, little, 128));
  EXPECT_FALSE(HoleCrop(cv::Mat(size, CV_8UC1, cv::Scalar(0)), known, 128));  // no hole
}

// A lattice facade whose foot no photo saw: filled from a crop around the slivers, the windows
// and wall come back as well as from the whole texture, and nothing else moves.
TEST(InpaintPlaneTextureTest, SmallHolesAreFilledFromACropAsWellAsFromTheWholeTexture) {
  const cv::Mat truth = LatticeFacade(1200, 900);
  PlaneTexture t;
  t.region = cv::Mat(truth.size(), CV_8UC1, cv::Scalar(255));
  t.observed = t.region.clone();
  t.observed(cv::Rect(200, 880, 160, 12)).setTo(0);
  t.observed(cv::Rect(700, 884, 120, 10)).setTo(0);
  const cv::Mat hole = t.observed == 0;
  t.image = truth.clone();
  t.image.setTo(cv::Scalar(0, 0, 255), hole);
  const cv::Mat input = t.image.clone(), known = t.observed.clone();
  InpaintOptions o;
  const nlohmann::json cropped = InpaintPlaneTexture(&t, o);
  ASSERT_TRUE(cropped.contains("crop")) << cropped.dump();
  EXPECT_EQ(cropped["filled_texels"], cv::countNonZero(hole));
  EXPECT_EQ(cv::countNonZero(t.inpainted != hole), 0);
  cv::Mat diff, moved;
  cv::absdiff(t.image, truth, diff);
  cv::transform(diff, moved, cv::Matx13f(1, 1, 1));
  EXPECT_EQ(cv::countNonZero((moved > 0) & (hole == 0)), 0);
  // The same holes filled from the whole texture, as before crops: the reference.
  const InpaintResult whole = Inpaint(input, known, o, DetectLineDirections(input, known), hole);
  const InpaintMetrics from_crop = MeasureInpainting(t.image, truth, hole);
  const InpaintMetrics from_whole = MeasureInpainting(whole.image, truth, hole);
  EXPECT_GT(from_crop.psnr, from_whole.psnr - 1.0);
  EXPECT_GT(from_crop.psnr, 35);  // 40 dB from either
}

}  // namespace
}  // namespace twintex
