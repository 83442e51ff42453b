#include "twintex/inpaint/shift_labels.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "test_util.h"
#include "twintex/eval/image_metrics.h"

namespace twintex {
namespace {

// A window-sized hole in a lattice facade, its shifts labelled at random among the lattice
// vectors: graph cuts bring the labelling to whole-window copies, so the seam energy falls and
// the hole is the facade again.
TEST(ShiftLabelsTest, GraphCutsTurnARandomLabellingIntoTheLattice) {
  const cv::Mat truth = test::LatticeFacade(320, 280);
  cv::Mat known(truth.size(), CV_8UC1, cv::Scalar(255));
  const cv::Rect hole_rect(120, 100, 70, 80);
  known(hole_rect).setTo(0);
  const cv::Mat hole = known == 0;
  const std::vector<cv::Point> shifts = {{40, 0},  {-40, 0},   {80, 0},  {-80, 0},
                                         {0, 56},  {0, -56},   {0, 112}, {0, -112},
                                         {40, 56}, {-40, -56}, {13, 7},  {-21, 30}};
  cv::Mat offsets(truth.size(), CV_32SC2, cv::Scalar(0, 0));
  std::mt19937 rng(3);
  std::uniform_int_distribution<size_t> pick(0, shifts.size() - 1);
  for (int y = hole_rect.y; y < hole_rect.br().y; ++y)
    for (int x = hole_rect.x; x < hole_rect.br().x; ++x) {
      const cv::Rect image(0, 0, known.cols, known.rows);
      cv::Point s;
      do s = shifts[pick(rng)];
      while (!image.contains({x + s.x, y + s.y}) || !known.at<uchar>(y + s.y, x + s.x));
      offsets.at<cv::Vec2i>(y, x) = cv::Vec2i(s.x, s.y);
    }
  auto fill = [&](const cv::Mat& off) {
    cv::Mat out = truth.clone();
    for (int y = hole_rect.y; y < hole_rect.br().y; ++y)
      for (int x = hole_rect.x; x < hole_rect.br().x; ++x) {
        const cv::Vec2i o = off.at<cv::Vec2i>(y, x);
        out.at<cv::Vec3b>(y, x) = truth.at<cv::Vec3b>(y + o[1], x + o[0]);
      }
    return out;
  };
  const double psnr_before = Psnr(fill(offsets)(hole_rect), truth(hole_rect));
  const double energy_before = ShiftLabelEnergy(truth, known, hole, offsets);
  ShiftLabelReport r;
  OptimizeShiftLabels(truth, known, hole, shifts, 3, &offsets, &r);
  EXPECT_DOUBLE_EQ(r.energy_before, energy_before);
  EXPECT_LT(r.energy_after, 0.1 * r.energy_before);
  EXPECT_DOUBLE_EQ(r.energy_after, ShiftLabelEnergy(truth, known, hole, offsets));
  EXPECT_GT(r.moves, 0);
  const double psnr_after = Psnr(fill(offsets)(hole_rect), truth(hole_rect));
  EXPECT_LT(psnr_before, 20);
  EXPECT_GT(psnr_after, 30);
  // Every shift taken is one of the labels, with a known source.
  for (int y = hole_rect.y; y < hole_rect.br().y; ++y)
    for (int x = hole_rect.x; x < hole_rect.br().x; ++x) {
      const cv::Vec2i o = offsets.at<cv::Vec2i>(y, x);
      EXPECT_TRUE(known.at<uchar>(y + o[1], x + o[0]));
    }
}

}  // namespace
}  // namespace twintex
