#include "twintex/scene/camera.h"

#include <gtest/gtest.h>

#include <cmath>

namespace twintex {
namespace {

// A camera of each model with distortion strong enough to matter (a few pixels at the border).
Camera MakeCamera(CameraModelId model) {
  Camera c;
  c.model = model;
  c.width = 1600;
  c.height = 1200;
  switch (model) {
    case CameraModelId::kSimplePinhole:
      c.params = {1000, 800, 600};
      break;
    case CameraModelId::kPinhole:
      c.params = {1000, 1010, 790, 610};
      break;
    case CameraModelId::kSimpleRadial:
      c.params = {1000, 800, 600, -0.05};
      break;
    case CameraModelId::kRadial:
      c.params = {1000, 800, 600, -0.05, 0.01};
      break;
    case CameraModelId::kOpenCV:
      c.params = {1000, 1010, 790, 610, -0.05, 0.01, 1e-3, -2e-3};
      break;
    case CameraModelId::kOpenCVFisheye:
      c.params = {600, 605, 800, 600, 0.02, -0.01, 0.003, -0.001};
      break;
    case CameraModelId::kFullOpenCV:
      c.params = {1000, 1010, 790, 610, -0.05, 0.01, 1e-3, -2e-3, 0.001, 0.01, 0.002, 0.0005};
      break;
    case CameraModelId::kFOV:
      c.params = {700, 705, 800, 600, 0.9};
      break;
    case CameraModelId::kSimpleRadialFisheye:
      c.params = {600, 800, 600, 0.02};
      break;
    case CameraModelId::kRadialFisheye:
      c.params = {600, 800, 600, 0.02, -0.005};
      break;
    case CameraModelId::kThinPrismFisheye:
      c.params = {600, 605, 800, 600, 0.02, -0.01, 1e-3, -1e-3, 0.003, -0.001, 5e-4, -5e-4};
      break;
  }
  return c;
}

class CameraModelTest : public ::testing::TestWithParam<int> {};

TEST_P(CameraModelTest, ParamCountAndNameRoundTrip) {
  const auto id = static_cast<CameraModelId>(GetParam());
  const Camera c = MakeCamera(id);
  EXPECT_EQ(static_cast<int>(c.params.size()), CameraModelNumParams(id));
  EXPECT_EQ(CameraModelFromName(CameraModelName(id)), id);
  EXPECT_TRUE(c.Check().empty()) << c.Check();
}

TEST_P(CameraModelTest, CamFromImgInvertsImgFromCam) {
  const Camera c = MakeCamera(static_cast<CameraModelId>(GetParam()));
  double worst = 0;
  int inverted = 0, total = 0;
  for (double x = 0; x <= c.width; x += 100)
    for (double y = 0; y <= c.height; y += 100) {
      ++total;
      Eigen::Vector2d n;
      // Fisheye corners beyond 90 degrees have no pinhole coordinates: refused, not wrong.
      if (!c.CamFromImg({x, y}, &n)) continue;
      ++inverted;
      const Eigen::Vector2d back = c.ImgFromCam(n);
      worst = std::max(worst, (back - Eigen::Vector2d(x, y)).norm());
    }
  EXPECT_LT(worst, 1e-8);
  EXPECT_GT(inverted, total * 3 / 4);
}

TEST_P(CameraModelTest, DistortionModelsActuallyDistort) {
  const Camera c = MakeCamera(static_cast<CameraModelId>(GetParam()));
  const Eigen::Vector2d corner(0.6, 0.45);
  const Eigen::Vector2d pinhole(c.FocalX() * corner.x() + c.PrincipalX(),
                                c.FocalY() * corner.y() + c.PrincipalY());
  const double shift = (c.ImgFromCam(corner) - pinhole).norm();
  if (c.IsPinhole())
    EXPECT_LT(shift, 1e-9);
  else
    EXPECT_GT(shift, 0.5);
}

INSTANTIATE_TEST_SUITE_P(AllColmapModels, CameraModelTest, ::testing::Range(0, kNumCameraModels),
                         [](const auto& info) {
                           return std::string(
                               CameraModelName(static_cast<CameraModelId>(info.param)));
                         });

TEST(CameraTest, KnownValuesOfOpenCVModel) {
  // u = 0.1, v = -0.2: r2 = 0.05, radial = k1 r2 + k2 r2^2.
  const Camera c{CameraModelId::kOpenCV, 100, 100, {500, 400, 50, 60, 0.1, 0.01, 0.001, 0.002}};
  const double u = 0.1, v = -0.2, r2 = 0.05, radial = 0.1 * r2 + 0.01 * r2 * r2;
  const double du = u * radial + 2 * 0.001 * u * v + 0.002 * (r2 + 2 * u * u);
  const double dv = v * radial + 2 * 0.002 * u * v + 0.001 * (r2 + 2 * v * v);
  const Eigen::Vector2d p = c.ImgFromCam({u, v});
  EXPECT_NEAR(p.x(), 500 * (u + du) + 50, 1e-12);
  EXPECT_NEAR(p.y(), 400 * (v + dv) + 60, 1e-12);
}

TEST(CameraTest, FisheyeIsEquidistant) {
  // Without distortion coefficients the fisheye radius is f * theta.
  const Camera c{CameraModelId::kRadialFisheye, 100, 100, {300, 50, 50, 0, 0}};
  const double theta = 1.2;  // beyond 45 degrees
  const Eigen::Vector2d p = c.ImgFromCam({std::tan(theta), 0});
  EXPECT_NEAR(p.x() - 50, 300 * theta, 1e-9);
}

TEST(CameraTest, CheckRejectsBadCameras) {
  Camera c = Camera::Pinhole(100, 80, 50, 50, 50, 40);
  EXPECT_TRUE(c.Check().empty());
  c.params[2] = std::nan("");
  EXPECT_NE(c.Check().find("not finite"), std::string::npos);
  c = Camera::Pinhole(100, 80, -5, 50, 50, 40);
  EXPECT_NE(c.Check().find("positive"), std::string::npos);
  c = Camera::Pinhole(100, 80, 50, 50, 50, 40);
  c.params.pop_back();
  EXPECT_NE(c.Check().find("needs 4 parameters"), std::string::npos);
}

TEST(ViewTest, ProjectsWithWorldToCameraPose) {
  View v;
  v.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  v.t = Eigen::Vector3d(0.5, -0.2, 4.0);
  const Camera c = Camera::Pinhole(640, 480, 500, 500, 320, 240);
  const Eigen::Vector3d X(0.3, 0.1, 1.0);
  const Eigen::Vector3d x = v.R * X + v.t;
  const auto p = v.Project(c, X);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x(), 500 * x.x() / x.z() + 320, 1e-12);
  EXPECT_NEAR(p->y(), 500 * x.y() / x.z() + 240, 1e-12);
  EXPECT_FALSE(v.Project(c, v.Center() - v.R.row(2).transpose()));  // behind the camera
  EXPECT_LT((v.Center() - (-v.R.transpose() * v.t)).norm(), 1e-15);
}

}  // namespace
}  // namespace twintex
