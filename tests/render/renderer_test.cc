#include "twintex/render/renderer.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "twintex/render/orthographic.h"

namespace twintex {
namespace {

// A 4 x 3 m quad in the plane z = 0 facing +z, textured with `texture` (u along x, v along y).
TexturedModel Quad(const cv::Mat& texture,
                   const Eigen::Vector3d& origin = Eigen::Vector3d::Zero()) {
  TexturedModel m;
  m.origin = origin;
  m.mesh.vertices = {{-2, -1.5, 0}, {2, -1.5, 0}, {2, 1.5, 0}, {-2, 1.5, 0}};
  m.mesh.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const uint32_t f[] = {0, 1, 2, 3};
  m.mesh.AddFace(f, f, -1, 0);
  m.atlases = {texture};
  return m;
}

// Camera at height `dist` above the quad, looking down (-z), image x along world +x.
View LookDown(double dist) {
  View v;
  v.R << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // camera y = -world y, camera z = -world z
  v.t = -v.R * Eigen::Vector3d(0, 0, dist);
  return v;
}

TEST(RendererTest, ColourCoverageDepthAndFaceOfAQuad) {
  cv::Mat tex(300, 400, CV_8UC3, cv::Scalar(0, 0, 200));       // red
  tex(cv::Rect(0, 0, 200, 150)).setTo(cv::Scalar(200, 0, 0));  // blue top-left (v up: +y, -x)
  const Renderer r(Quad(tex));
  const Camera cam = Camera::Pinhole(200, 200, 100, 100, 100, 100);
  const RenderResult out = r.Render(cam, LookDown(5), Eigen::Vector3d::Zero());
  // The quad spans x in [-2, 2] -> pixels 100 +- 40; y in [-1.5, 1.5] -> 100 -+ 30.
  EXPECT_FLOAT_EQ(out.coverage.at<float>(100, 100), 1.0f);
  EXPECT_FLOAT_EQ(out.coverage.at<float>(10, 10), 0.0f);
  EXPECT_EQ(out.face_id.at<int32_t>(100, 100), 0);
  EXPECT_EQ(out.face_id.at<int32_t>(10, 10), -1);
  EXPECT_NEAR(out.depth.at<float>(100, 100), 5.0f, 1e-4);
  // World (-1, +1) is the texture's top-left quarter (blue); the camera flips y, so it is at
  // image (100 - 20, 100 - 20).
  const cv::Vec3f blue = out.color.at<cv::Vec3f>(80, 80), red = out.color.at<cv::Vec3f>(120, 120);
  EXPECT_NEAR(blue[0], 200, 1);
  EXPECT_NEAR(blue[2], 0, 1);
  EXPECT_NEAR(red[2], 200, 1);
  // Coverage is fractional on the silhouette (supersampling): pixel column 60 holds the edge.
  double partial = 0;
  for (int y = 75; y < 125; ++y)
    partial += out.coverage.at<float>(y, 59) + out.coverage.at<float>(y, 60);
  EXPECT_GT(partial, 0);
}

TEST(RendererTest, MipmapsRemoveAliasingFarAway) {
  // One-texel stripes seen from far away must average to grey, not alias into patterns.
  cv::Mat tex(512, 512, CV_8UC3);
  for (int c = 0; c < 512; ++c) tex.col(c).setTo(cv::Scalar::all(c % 2 ? 255 : 0));
  const Renderer r(Quad(tex));
  // 40 m away with f = 1000: the quad is 100 px wide, a pixel covers 5 texels.
  const Camera cam = Camera::Pinhole(400, 400, 1000, 1000, 200, 200);
  RenderOptions with, without;
  without.mipmaps = false;
  without.supersampling = 1;
  const cv::Rect inner(170, 180, 60, 40);
  cv::Scalar mean, sd_with, sd_without;
  cv::meanStdDev(r.Render(cam, LookDown(40), Eigen::Vector3d::Zero(), with).color(inner), mean,
                 sd_with);
  EXPECT_NEAR(mean[0], 127.5, 10);
  cv::meanStdDev(r.Render(cam, LookDown(40), Eigen::Vector3d::Zero(), without).color(inner), mean,
                 sd_without);
  EXPECT_LT(sd_with[0], 10);
  EXPECT_GT(sd_without[0], 4 * sd_with[0]);
}

TEST(RendererTest, DeterministicAndFrameIndependent) {
  cv::Mat tex(64, 64, CV_8UC3);
  cv::randu(tex, 0, 255);
  const Renderer local(Quad(tex));
  // The same quad far from the world origin (georeferenced): the pose moves with it.
  const Eigen::Vector3d far(512345, 5412345, 300);
  const Renderer geo(Quad(tex, far));
  const Camera cam = Camera::Pinhole(120, 90, 80, 80, 60, 45);
  const View v = LookDown(6);
  const RenderResult a = local.Render(cam, v, Eigen::Vector3d::Zero());
  const RenderResult b = local.Render(cam, v, Eigen::Vector3d::Zero());
  EXPECT_EQ(cv::norm(a.color, b.color, cv::NORM_INF), 0.0);
  // The view expressed in a frame with origin `far` sees the same thing.
  const RenderResult c = geo.Render(cam, v, far);
  EXPECT_LT(cv::norm(a.color, c.color, cv::NORM_INF), 1e-3);
  // A view in world coordinates (origin 0) moved to the geo model's frame.
  const View world = ChangeViewOrigin(v, far, Eigen::Vector3d::Zero());
  const RenderResult d = geo.Render(cam, world, Eigen::Vector3d::Zero());
  EXPECT_LT(cv::norm(a.color, d.color, cv::NORM_INF), 1e-2);
}

TEST(RendererTest, DistortedCameraRendersDistortedImage) {
  cv::Mat tex(64, 64, CV_8UC3, cv::Scalar::all(200));
  const Renderer r(Quad(tex));
  const Camera pin = Camera::Pinhole(200, 200, 100, 100, 100, 100);
  const Camera dist{CameraModelId::kRadial, 200, 200, {100, 100, 100, -0.2, 0.0}};
  const double pin_area = cv::sum(r.Render(pin, LookDown(5), Eigen::Vector3d::Zero()).coverage)[0];
  const double dist_area =
      cv::sum(r.Render(dist, LookDown(5), Eigen::Vector3d::Zero()).coverage)[0];
  EXPECT_LT(dist_area, 0.97 * pin_area);  // barrel distortion shrinks the quad
}

TEST(OrthographicTest, RectifiesThePlane) {
  cv::Mat tex(300, 400, CV_8UC3);
  cv::randu(tex, 0, 255);
  const Renderer r(Quad(tex));
  PlaneRaster p;
  p.corner = {-2, 1.5, 0};
  p.u = Eigen::Vector3d::UnitX();
  p.v = Eigen::Vector3d::UnitY();
  p.normal = Eigen::Vector3d::UnitZ();
  p.texel = 0.01;
  p.width = 400;
  p.height = 300;
  const OrthographicResult o = RenderOrthographic(r, p, 1.0);
  EXPECT_EQ(cv::countNonZero(o.hit), 400 * 300);
  cv::Mat diff;
  cv::absdiff(o.color, tex, diff);
  EXPECT_LT(cv::mean(diff)[0], 1.0);  // texel for texel
}

}  // namespace
}  // namespace twintex
