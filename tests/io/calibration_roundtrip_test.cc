// Round trips between all calibration formats: every 3D point projects to the same pixel.
#include <gtest/gtest.h>

#include "test_util.h"
#include "twintex/io/camera_files_io.h"
#include "twintex/io/colmap_io.h"
#include "twintex/scene/scene_loader.h"
#include "twintex/synth/demo_scene.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;
using test::TempDir;

// Largest pixel distance between the projections of `a`'s points through `a` and `b`, matching
// views by name, over the points that fall inside the photo.
double MaxProjectionDifference(const Scene& a, const Scene& b, size_t* compared) {
  double worst = 0;
  *compared = 0;
  EXPECT_EQ(a.views.size(), b.views.size());
  for (const View& va : a.views) {
    const auto it = std::find_if(b.views.begin(), b.views.end(),
                                 [&](const View& v) { return v.name == va.name; });
    if (it == b.views.end()) {
      ADD_FAILURE() << "view " << va.name << " missing";
      continue;
    }
    for (const Point3D& p : a.points3d) {
      const Eigen::Vector3d X = p.xyz + a.origin;
      const auto pa = va.Project(a.CameraOf(va), X - a.origin);
      const auto pb = it->Project(b.CameraOf(*it), X - b.origin);
      const Camera& ca = a.CameraOf(va);
      // Points that land in the photo: elsewhere (near the camera plane) tiny pose rounding
      // differences are magnified without meaning anything.
      if (!pa || !pb || pa->x() < 0 || pa->y() < 0 || pa->x() > ca.width || pa->y() > ca.height)
        continue;
      worst = std::max(worst, (*pa - *pb).norm());
      ++*compared;
    }
  }
  return worst;
}

// Writes a demo scene, converts it to every format with the CLI, reloads and compares.
void ExpectAllFormatsAgree(const DemoSceneOptions& options) {
  TempDir tmp;
  WriteDemoScene(options, tmp / "scene");
  const Scene reference = LoadScene(ResolveSceneFolder(tmp / "scene"));
  ASSERT_GT(reference.points3d.size(), 50u);
  for (const std::string to : {"colmap-text", "colmap-bin", "cam"}) {
    const fs::path out = tmp / to;
    const auto r = test::RunCli("convert " + (tmp / "scene").string() + " --to " + to + " --out " +
                                out.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    SceneInput in;
    in.images = tmp / "scene" / "images";
    in.cameras = out;
    const Scene converted = LoadScene(in);
    size_t n = 0;
    const double worst = MaxProjectionDifference(reference, converted, &n);
    EXPECT_GT(n, 100u);
    EXPECT_LT(worst, 1e-6) << "through " << to;
  }
}

TEST(CalibrationRoundTrip, AllFormatsProjectIdentically) {
  DemoSceneOptions o;
  o.width = 96;
  o.height = 72;
  ExpectAllFormatsAgree(o);
}

TEST(CalibrationRoundTrip, GeoreferencedSceneKeepsPrecision) {
  DemoSceneOptions o;
  o.width = 96;
  o.height = 72;
  o.world_offset = Eigen::Vector3d(512345.678, 5412345.321, 250.0);  // UTM-like
  TempDir tmp;
  WriteDemoScene(o, tmp / "scene");
  const Scene s = LoadScene(ResolveSceneFolder(tmp / "scene"));
  EXPECT_GT(s.origin.norm(), 1e6);                             // a local origin was chosen
  EXPECT_LT(s.mesh->Bounds().max.cwiseAbs().maxCoeff(), 100);  // local coordinates are small
  ExpectAllFormatsAgree(o);
}

TEST(CalibrationRoundTrip, DistortedCameraToCamWritesUndistortedImages) {
  DemoSceneOptions o;
  o.width = 96;
  o.height = 72;
  o.num_views = 3;
  o.camera_model = CameraModelId::kOpenCV;
  o.distortion = {-0.2, 0.05, 0.001, 0.001};
  TempDir tmp;
  WriteDemoScene(o, tmp / "scene");
  const auto r = test::RunCli("convert " + (tmp / "scene").string() + " --to cam --out " +
                              (tmp / "cams").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The .cam folder now holds pinhole cameras and their undistorted images: a scene of its own.
  SceneInput in;
  in.images = tmp / "cams";
  in.cameras = tmp / "cams";
  const Scene cams = LoadScene(in);
  ASSERT_EQ(cams.views.size(), 3u);
  for (const auto& [id, c] : cams.cameras) EXPECT_TRUE(c.IsPinhole());
  // Points project to the undistorted location: pinhole of the distorted camera.
  const Scene ref = LoadScene(ResolveSceneFolder(tmp / "scene"));
  const Camera pin = ref.cameras.at(1).UndistortedPinhole();
  for (const Point3D& p : ref.points3d) {
    const auto a = ref.views[0].Project(pin, p.xyz);
    const auto b = cams.views[0].Project(cams.CameraOf(cams.views[0]), p.xyz);
    ASSERT_TRUE(a && b);
    EXPECT_LT((*a - *b).norm(), 1e-6);
  }
}

TEST(CalibrationRoundTrip, ColmapTextAndBinaryGiveIdenticalScenes) {
  DemoSceneOptions o;
  o.width = 96;
  o.height = 72;
  o.camera_model = CameraModelId::kFullOpenCV;
  o.distortion = {-0.1, 0.01, 0.001, 0.002, 0.001, 0.01, 0.002, 0.0005};
  const Scene s = MakeDemoScene(o);
  TempDir tmp;
  fs::create_directories(tmp / "txt");
  fs::create_directories(tmp / "bin");
  WriteColmapText(s, tmp / "txt");
  WriteColmapBinary(s, tmp / "bin");
  Scene t, b;
  ReadColmapText(tmp / "txt", &t);
  ReadColmapBinary(tmp / "bin", &b);
  ASSERT_EQ(t.cameras.size(), b.cameras.size());
  for (const auto& [id, c] : t.cameras) {
    EXPECT_EQ(c.model, b.cameras.at(id).model);
    EXPECT_EQ(c.params, b.cameras.at(id).params);  // bit-identical through %.17g
    EXPECT_EQ(c.width, b.cameras.at(id).width);
  }
  ASSERT_EQ(t.views.size(), b.views.size());
  for (size_t i = 0; i < t.views.size(); ++i) {
    EXPECT_EQ(t.views[i].name, b.views[i].name);
    EXPECT_EQ(t.views[i].R, b.views[i].R);
    EXPECT_EQ(t.views[i].t, b.views[i].t);
    ASSERT_EQ(t.views[i].points2d.size(), b.views[i].points2d.size());
    for (size_t k = 0; k < t.views[i].points2d.size(); ++k) {
      EXPECT_EQ(t.views[i].points2d[k].xy, b.views[i].points2d[k].xy);
      EXPECT_EQ(t.views[i].points2d[k].point3d_id, b.views[i].points2d[k].point3d_id);
    }
  }
  ASSERT_EQ(t.points3d.size(), b.points3d.size());
  for (size_t i = 0; i < t.points3d.size(); ++i) {
    EXPECT_EQ(t.points3d[i].xyz, b.points3d[i].xyz);
    EXPECT_EQ(t.points3d[i].rgb, b.points3d[i].rgb);
    EXPECT_EQ(t.points3d[i].track.size(), b.points3d[i].track.size());
  }
  // And the written model equals the in-memory one.
  EXPECT_LT((t.views[0].R - s.views[0].R).norm(), 1e-15);
}

// Acceptance (#2): castle-P19's COLMAP model converted to .cam projects every points3D entry
// within 1e-6 px of COLMAP's projection. The three shipped calibrations agree as well.
class DatasetCalibrationTest : public ::testing::TestWithParam<std::string> {};

TEST_P(DatasetCalibrationTest, ConvertToCamMatchesColmapProjection) {
  const fs::path root = test::Dataset(GetParam());
  if (root.empty()) GTEST_SKIP() << "../shared/datasets/" << GetParam() << " not present";
  TempDir tmp;
  const auto r =
      test::RunCli("convert " + root.string() + " --to cam --out " + (tmp / "cams").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Scene colmap = LoadScene(ResolveSceneFolder(root));
  SceneInput in;
  in.images = root / "images";
  in.cameras = tmp / "cams";
  const Scene cams = LoadScene(in);
  size_t n = 0;
  const double worst = MaxProjectionDifference(colmap, cams, &n);
  EXPECT_LT(worst, 1e-6);
  std::printf("%s: COLMAP -> .cam, %zu projections, max difference %.3g px\n", GetParam().c_str(),
              n, worst);
  EXPECT_GT(n, colmap.points3d.size());  // every point, in every photo it falls in

  // The dataset's own cams/ and strecha/ files describe the same cameras (to their printed
  // precision: 6 significant digits in strecha/, 12 in cams/).
  for (const char* other : {"cams", "strecha"}) {
    in.cameras = root / other;
    const Scene s = LoadScene(in);
    EXPECT_LT(MaxProjectionDifference(colmap, s, &n), 0.1) << other;
  }
}

INSTANTIATE_TEST_SUITE_P(Strecha, DatasetCalibrationTest,
                         ::testing::Values("castle-P19", "herz-jesu-P8"), [](const auto& info) {
                           std::string s = info.param;
                           std::replace(s.begin(), s.end(), '-', '_');
                           return s;
                         });

}  // namespace
}  // namespace twintex
