#include "twintex/stitch/reference_registration.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "twintex/core/subpixel.h"
#include "twintex/stitch/edge_registration.h"

namespace twintex {
namespace {
constexpr int kReferenceMinOverlap = 2500;  // texels
constexpr double kReferenceMinScore = 0.5;

}  // namespace

ReferenceRegistration RegisterToReference(const cv::Mat& gray, const cv::Mat& mask,
                                          const cv::Mat& reference, const cv::Mat& reference_mask,
                                          int radius) {
  ReferenceRegistration out;
  cv::Mat inner, overlap;
  cv::erode(reference_mask, inner,
            cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1)));
  overlap = inner & mask;
  // The whole search window inside the images (the erosion does not see the image's border).
  const cv::Rect interior(radius, radius, overlap.cols - 2 * radius, overlap.rows - 2 * radius);
  if (interior.width <= 0 || interior.height <= 0) return out;
  cv::Mat kept(overlap.size(), CV_8UC1, cv::Scalar(0));
  overlap(interior).copyTo(kept(interior));
  overlap = kept;
  out.overlap = cv::countNonZero(overlap);
  if (out.overlap < kReferenceMinOverlap) return out;
  // The gradient magnitudes where the match reads them: the template's box in this image, the
  // search window in the reference.
  const cv::Rect box = cv::boundingRect(overlap);
  const cv::Rect search(box.x - radius, box.y - radius, box.width + 2 * radius,
                        box.height + 2 * radius);
  const cv::Mat a = EdgeMagnitude(gray, box), b = EdgeMagnitude(reference, search);
  cv::Mat templ_mask;
  overlap(box).convertTo(templ_mask, CV_32F, 1.0 / 255);
  cv::Mat result;
  cv::matchTemplate(b, a, result, cv::TM_CCOEFF_NORMED, templ_mask);
  cv::Point best;
  double value = 0;
  cv::minMaxLoc(result, nullptr, &value, nullptr, &best);
  out.score = value;
  if (!(value >= kReferenceMinScore) || best.x == 0 || best.y == 0 || best.x == result.cols - 1 ||
      best.y == result.rows - 1)
    return out;  // weak, or on the search's edge
  auto at = [&](int dx, int dy) { return result.at<float>(best.y + dy, best.x + dx); };
  const double dx = ParabolaPeakOffset(at(-1, 0), at(0, 0), at(1, 0));
  const double dy = ParabolaPeakOffset(at(0, -1), at(0, 0), at(0, 1));
  // The template at `box` matches the reference at search.tl + best: content at q belongs at
  // q + shift.
  out.shift = Eigen::Vector2d(search.x + best.x + dx - box.x, search.y + best.y + dy - box.y);
  out.determined = true;
  return out;
}

}  // namespace twintex
