#include "twintex/scene/undistort.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "twintex/synth/demo_scene.h"

namespace twintex {
namespace {

// The same views rendered through a distorted camera and through its pinhole part: undistorting
// the first must give the second (up to resampling).
void ExpectUndistortionMatchesPinholeRender(CameraModelId model, std::vector<double> distortion) {
  DemoSceneOptions o;
  o.width = 320;
  o.height = 240;
  o.num_views = 2;
  o.camera_model = model;
  o.distortion = distortion;
  const Scene distorted = MakeDemoScene(o);
  Scene pinhole = distorted;
  pinhole.cameras[1] = distorted.cameras.at(1).UndistortedPinhole();
  ASSERT_FALSE(distorted.cameras.at(1).IsPinhole());
  for (size_t i = 0; i < distorted.views.size(); ++i) {
    const cv::Mat raw = RenderDemoPhoto(distorted, i);
    const cv::Mat truth = RenderDemoPhoto(pinhole, i);
    const cv::Mat undistorted = UndistortImage(raw, distorted.cameras.at(1));
    ASSERT_EQ(undistorted.size(), truth.size());
    // Compare away from the border, where the undistorted image has no source pixels.
    const cv::Rect inner(20, 20, o.width - 40, o.height - 40);
    cv::Mat diff;
    cv::absdiff(undistorted(inner), truth(inner), diff);
    const double mean_undistorted = cv::mean(diff)[0];
    cv::absdiff(raw(inner), truth(inner), diff);
    const double mean_raw = cv::mean(diff)[0];
    EXPECT_LT(mean_undistorted, 4.0) << "view " << i;
    EXPECT_LT(mean_undistorted, 0.5 * mean_raw) << "view " << i;  // distortion mattered
  }
}

TEST(UndistortTest, OpenCVModel) {
  ExpectUndistortionMatchesPinholeRender(CameraModelId::kOpenCV, {-0.25, 0.08, 0.002, -0.001});
}
TEST(UndistortTest, FisheyeModel) {
  ExpectUndistortionMatchesPinholeRender(CameraModelId::kOpenCVFisheye, {0.05, -0.02, 0, 0});
}

TEST(UndistortTest, PinholeIsUntouched) {
  const Camera c = Camera::Pinhole(64, 48, 50, 50, 32, 24);
  cv::Mat img(48, 64, CV_8UC3, cv::Scalar(1, 2, 3));
  EXPECT_EQ(UndistortImage(img, c).data, img.data);
}

TEST(UndistortTest, ReducedPinholeScalesIntrinsics) {
  const Camera c = Camera::Pinhole(3072, 2048, 2759.48, 2764.16, 1520.69, 1006.81);
  const Camera r = ReducedPinhole(c, cv::Size(1536, 1024));
  EXPECT_DOUBLE_EQ(r.FocalX(), 2759.48 / 2);
  EXPECT_DOUBLE_EQ(r.PrincipalY(), 1006.81 / 2);
}

}  // namespace
}  // namespace twintex
