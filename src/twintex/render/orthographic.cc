#include "twintex/render/orthographic.h"

#include <tbb/parallel_for.h>

namespace twintex {

OrthographicResult RenderOrthographic(const Renderer& renderer, const PlaneRaster& p, double offset,
                                      const cv::Mat& region) {
  OrthographicResult r;
  r.color = cv::Mat(p.height, p.width, CV_8UC3, cv::Scalar::all(0));
  r.hit = cv::Mat(p.height, p.width, CV_8UC1, cv::Scalar(0));
  r.distance = cv::Mat(p.height, p.width, CV_32FC1, cv::Scalar(0));
  const Eigen::Vector3f dir = (-p.normal).cast<float>();
  const float footprint = static_cast<float>(p.texel / std::max(offset, 1e-6));
  tbb::parallel_for(0, p.height, [&](int row) {
    for (int col = 0; col < p.width; ++col) {
      if (!region.empty() && !region.at<uchar>(row, col)) continue;
      const Eigen::Vector3d start = p.TexelCenter(col, row) + offset * p.normal - renderer.origin();
      const RayHit hit = renderer.Trace(start.cast<float>(), dir, footprint);
      if (!hit.hit) continue;
      r.distance.at<float>(row, col) = hit.distance;
      if (!hit.textured) continue;
      r.hit.at<uchar>(row, col) = 255;
      r.color.at<cv::Vec3b>(row, col) =
          cv::Vec3b(cv::saturate_cast<uchar>(hit.color[0]), cv::saturate_cast<uchar>(hit.color[1]),
                    cv::saturate_cast<uchar>(hit.color[2]));
    }
  });
  return r;
}

}  // namespace twintex
