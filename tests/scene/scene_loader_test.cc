#include "twintex/scene/scene_loader.h"

#include <gtest/gtest.h>

#include "test_util.h"
#include "twintex/core/error.h"
#include "twintex/io/camera_files_io.h"
#include "twintex/io/mesh_io.h"
#include "twintex/synth/demo_scene.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;
using test::TempDir;

TEST(SceneLoaderTest, RecognisesTwinTexLayoutCaseInsensitively) {
  // The authors' layout: Scene/NAME.JPG + Scene/NAME.CAM, Mesh/simplify_mesh.ply.
  TempDir tmp;
  test::WriteSmallBoxScene(tmp / "demo", 3);
  fs::create_directories(tmp / "tt" / "Scene");
  fs::create_directories(tmp / "tt" / "Mesh");
  for (const char* stem : {"0000", "0001", "0002"}) {
    fs::copy_file(tmp / "demo" / "images" / (std::string(stem) + ".jpg"),
                  tmp / "tt" / "Scene" / ("IMG_" + std::string(stem) + ".JPG"));
    fs::copy_file(tmp / "demo" / "cams" / (std::string(stem) + ".cam"),
                  tmp / "tt" / "Scene" / ("img_" + std::string(stem) + ".CAM"));
  }
  fs::copy_file(tmp / "demo" / "proxy.ply", tmp / "tt" / "Mesh" / "simplify_mesh.ply");
  fs::copy_file(tmp / "demo" / "proxy.ply", tmp / "tt" / "Mesh" / "original_mesh.ply");
  const SceneInput in = ResolveSceneFolder(tmp / "tt");
  EXPECT_EQ(in.layout, "twintex");
  EXPECT_EQ(in.occluder_mesh.filename(), "original_mesh.ply");
  const Scene s = LoadScene(in);
  EXPECT_EQ(s.format, CalibrationFormat::kMveCam);
  ASSERT_EQ(s.views.size(), 3u);
  EXPECT_EQ(s.views[0].name, "IMG_0000.JPG");
  EXPECT_EQ(s.CameraOf(s.views[0]).width, 64);
  ASSERT_TRUE(s.mesh);
  EXPECT_EQ(s.mesh->NumFaces(), 6u);
}

TEST(SceneLoaderTest, CamFilesBesideTheImages) {
  TempDir tmp;
  test::WriteSmallBoxScene(tmp / "demo", 2);
  for (const auto& e : fs::directory_iterator(tmp / "demo" / "cams"))
    fs::copy_file(e.path(), tmp / "demo" / "images" / e.path().filename());
  SceneInput in;
  in.images = in.cameras = tmp / "demo" / "images";
  EXPECT_EQ(LoadScene(in).views.size(), 2u);
}

TEST(SceneLoaderTest, RadialCamRoundTripsExactly) {
  // Bundler k2k4 distortion in .cam (d1 != 0) is our RADIAL model.
  const Camera c{CameraModelId::kRadial, 640, 480, {500, 320, 240, -0.05, 0.01}};
  ASSERT_TRUE(RepresentableAsCam(c));
  TempDir tmp;
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  WriteCamFile(tmp / "a.cam", c, R, Eigen::Vector3d(1, 2, 3));
  const CamFile cam = ReadCamFile(tmp / "a.cam");
  const Camera back = CameraFromCamFile(cam, 640, 480, tmp / "a.cam");
  EXPECT_EQ(back.model, CameraModelId::kRadial);
  for (size_t i = 0; i < c.params.size(); ++i) EXPECT_NEAR(back.params[i], c.params[i], 1e-12);
  EXPECT_LT((cam.R - R).norm(), 1e-15);
  // Single-coefficient distortion is VisualSfM's inverse model in texrecon: refused, not guessed.
  const Camera simple{CameraModelId::kSimpleRadial, 640, 480, {500, 320, 240, -0.05}};
  EXPECT_FALSE(RepresentableAsCam(simple));
  test::WriteText(tmp / "v.cam", "0 0 0 1 0 0 0 1 0 0 0 1\n0.8 -0.1 0 1 0.5 0.5\n");
  EXPECT_THROW(CameraFromCamFile(ReadCamFile(tmp / "v.cam"), 640, 480, tmp / "v.cam"), InputError);
}

TEST(SceneLoaderTest, OrdinarySceneKeepsZeroOrigin) {
  TempDir tmp;
  test::WriteSmallBoxScene(tmp / "demo", 2);
  EXPECT_TRUE(LoadScene(ResolveSceneFolder(tmp / "demo")).origin.isZero());
}

TEST(SceneLoaderTest, UnrecognisedFolderSaysWhatItExpected) {
  TempDir tmp;
  fs::create_directories(tmp / "empty");
  try {
    ResolveSceneFolder(tmp / "empty");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("not a recognised scene folder"), std::string::npos);
  }
}

}  // namespace
}  // namespace twintex
