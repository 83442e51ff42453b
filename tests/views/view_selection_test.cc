#include "twintex/views/view_selection.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "test_util.h"
#include "twintex/eval/image_metrics.h"
#include "twintex/io/mesh_io.h"
#include "twintex/planes/plane.h"
#include "twintex/scene/scene_loader.h"
#include "twintex/synth/synth_scene.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

// A candidate covering columns [c0, c1) of a 100 x 50 raster, seen from `direction`.
ProjectedImage Candidate(int c0, int c1, const Eigen::Vector3d& direction, uchar grey) {
  ProjectedImage p;
  p.image = cv::Mat(50, 100, CV_8UC3, cv::Scalar::all(grey));
  for (int c = 0; c < 100; c += 10) p.image.col(c).setTo(cv::Scalar::all(grey + 50));  // equal G
  p.mask = cv::Mat(50, 100, CV_8UC1, cv::Scalar(0));
  p.mask(cv::Rect(c0, 0, c1 - c0, 50)).setTo(255);
  p.direction = direction.normalized();
  return p;
}

PlaneCandidates Candidates(std::vector<ProjectedImage> images) {
  PlaneCandidates c;
  c.raster.width = 100;
  c.raster.height = 50;
  c.raster.normal = Eigen::Vector3d(0, -1, 0);  // views look along +y
  c.region = cv::Mat(50, 100, CV_8UC1, cv::Scalar(255));
  c.images = std::move(images);
  return c;
}

TEST(ViewSelectionTest, CoversThePlaneAndStops) {
  const Eigen::Vector3d front(0, 1, 0);
  auto c =
      Candidates({Candidate(0, 60, front, 100), Candidate(40, 100, front, 100),
                  Candidate(10, 50, front, 100), Candidate(0, 100, Eigen::Vector3d(1, 1, 0), 100)});
  const Selection s = SelectViews(c, SelectOptions());
  EXPECT_NEAR(s.coverage_candidates, 1.0, 1e-12);
  ASSERT_FALSE(s.steps.empty());
  EXPECT_NEAR(s.steps.back().coverage_after, 1.0, 1e-12);
  for (const auto& st : s.steps) EXPECT_GT(st.incremental, 0);  // never a useless view
  EXPECT_LE(s.steps.size(), 2u);
}

TEST(ViewSelectionTest, PerspectiveTermFollowsEquation4) {
  // Only Q_persp: the first pick is the most frontal; D_n uses 2/pi, D_theta 1/pi.
  SelectOptions o;
  o.lambda_gradient = o.lambda_consistency = o.lambda_smooth = 0;
  o.lambda_persp = 1;
  const Eigen::Vector3d front(0, 1, 0), oblique = Eigen::Vector3d(1, 1, 0).normalized();
  auto c = Candidates({Candidate(0, 50, oblique, 100), Candidate(0, 50, front, 100),
                       Candidate(50, 100, oblique, 100)});
  const Selection s = SelectViews(c, o);
  ASSERT_EQ(s.steps.size(), 2u);
  EXPECT_EQ(s.steps[0].candidate, 1u);
  EXPECT_NEAR(s.steps[0].q_persp, 1.0, 1e-12);
  // Second: oblique (45 degrees): 1 - (2/pi * pi/4 + 1/pi * pi/4) / 2 = 1 - 3/8.
  EXPECT_EQ(s.steps[1].candidate, 2u);
  EXPECT_NEAR(s.steps[1].q_persp, 1 - 3.0 / 8, 1e-9);
}

TEST(ViewSelectionTest, SmoothnessPrefersConsistentColours) {
  SelectOptions o;
  o.lambda_persp = 0;
  o.lambda_consistency = 0;  // Q_smooth alone decides between equal candidates
  const Eigen::Vector3d front(0, 1, 0);
  // After the first view, two candidates add the same area; the one matching the first on the
  // overlap wins.
  auto c = Candidates({Candidate(0, 60, front, 100), Candidate(40, 100, front, 200),
                       Candidate(40, 100, front, 100)});
  o.tau = 0;
  const Selection s = SelectViews(c, o);
  ASSERT_GE(s.steps.size(), 2u);
  EXPECT_EQ(s.steps[0].candidate, 0u);
  EXPECT_EQ(s.steps[1].candidate, 2u);
  EXPECT_NEAR(s.steps[1].q_smooth, 1.0, 1e-9);
}

// The largest plane whose normal is within about 8 degrees of `normal`, or null.
const Plane* PlaneFacing(const std::vector<Plane>& planes, const Eigen::Vector3d& normal) {
  const Plane* best = nullptr;
  for (const Plane& p : planes)
    if (p.normal.dot(normal) > 0.99 && (!best || p.area > best->area)) best = &p;
  return best;
}

// A synthetic scene written to a temporary folder and loaded, its planes, and the largest one
// facing `normal` (PlaneFacing).
struct SynthPlaneScene {
  SynthPlaneScene(const synth::SynthOptions& options, const Eigen::Vector3d& normal) {
    WriteSynthScene(options, tmp.path());
    scene = LoadScene(ResolveSceneFolder(tmp.path()));
    planes = SegmentPlanes(*scene.mesh, Eigen::Vector3d::UnitZ());
    plane = PlaneFacing(planes, normal);
  }
  test::TempDir tmp;
  Scene scene;
  std::vector<Plane> planes;
  const Plane* plane = nullptr;
};

// The projection is geometrically right: a frontal candidate rectified on the ground-truth
// raster matches the true texture where the wall coincides with the proxy.
TEST(ProjectedImageTest, RectifiedPhotoMatchesGroundTruthTexture) {
  test::TempDir tmp;
  synth::SynthOptions o = test::SmallPreset("facade", 640, 480, 6);
  o.occluders = false;
  o.exposure_range = o.white_balance_range = o.vignetting = 0;
  WriteSynthScene(o, tmp.path());
  const Scene scene = LoadScene(ResolveSceneFolder(tmp.path()));
  const auto planes = SegmentPlanes(*scene.mesh, Eigen::Vector3d::UnitZ());
  const auto gt = nlohmann::json::parse(test::ReadText(tmp / "gt" / "planes.json"))["planes"];
  // The front wall: normal -y.
  const Plane* wall = PlaneFacing(planes, -Eigen::Vector3d::UnitY());
  ASSERT_TRUE(wall);
  const nlohmann::json* truth = nullptr;
  for (const auto& g : gt)
    if (g["normal"][1].get<double>() < -0.99 &&
        std::string(g["name"]).find("wall") != std::string::npos)
      truth = &g;
  ASSERT_TRUE(truth);
  ViewOptions vo;
  vo.texel_size = (*truth)["texel_size"];
  const RayCaster occluders(*scene.mesh);
  PhotoCache photos(scene, 1 << 30);
  const PlaneCandidates c =
      FindCandidates(*wall, scene, {}, occluders, scene.mesh->Bounds().Diagonal(), &photos, vo);
  ASSERT_EQ(c.raster.width, (*truth)["width"].get<int>());
  ASSERT_EQ(c.raster.height, (*truth)["height"].get<int>());
  ASSERT_FALSE(c.images.empty());
  const cv::Mat texture = cv::imread((tmp / "gt" / std::string((*truth)["texture"])).string());
  const cv::Mat mask =
      cv::imread((tmp / "gt" / std::string((*truth)["mask"])).string(), cv::IMREAD_GRAYSCALE);
  double best = 0;
  for (const ProjectedImage& p : c.images) {
    const cv::Mat both = p.mask & mask(p.Roi()), truth = texture(p.Roi());
    if (cv::countNonZero(both) < static_cast<int>(both.total() / 4)) continue;
    best = std::max(best, Ssim(p.image, truth, both));
    // A 3-texel shift of the same projection scores lower (the metric sees misalignment).
    cv::Mat shifted;
    cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 3, 0, 1, 0);
    cv::warpAffine(p.image, shifted, M, p.image.size());
    EXPECT_LT(Ssim(shifted, truth, both), Ssim(p.image, truth, both));
  }
  EXPECT_GT(best, 0.6);
  EXPECT_EQ(photos.decodes(), c.images.size());  // each photo decoded once
}

// The photos in the cache are shared between planes: projecting a plane must not change them
// (a plane projected again, with photos another plane already used, is the same).
TEST(ProjectedImageTest, ProjectingLeavesTheCachedPhotosAsTheyWere) {
  const SynthPlaneScene s(test::SmallPreset("facade", 640, 480, 4), -Eigen::Vector3d::UnitY());
  ASSERT_TRUE(s.plane);
  const Scene& scene = s.scene;
  const Plane* wall = s.plane;
  const RayCaster occluders(*scene.mesh);
  PhotoCache photos(scene, 1 << 30);
  ViewOptions fine, coarse;
  const PlaneCandidates first =
      FindCandidates(*wall, scene, {}, occluders, scene.mesh->Bounds().Diagonal(), &photos, fine);
  ASSERT_FALSE(first.images.empty());
  // Texels 1.6 photo pixels wide: the photos are blurred before sampling.
  coarse.texel_size = 1.6 * first.raster.texel;
  const auto blurred =
      FindCandidates(*wall, scene, {}, occluders, scene.mesh->Bounds().Diagonal(), &photos, coarse);
  const PlaneCandidates again =
      FindCandidates(*wall, scene, {}, occluders, scene.mesh->Bounds().Diagonal(), &photos, fine);
  ASSERT_FALSE(blurred.images.empty());
  ASSERT_EQ(again.images.size(), first.images.size());
  for (size_t k = 0; k < first.images.size(); ++k)
    EXPECT_EQ(cv::norm(first.images[k].image, again.images[k].image, cv::NORM_INF), 0)
        << first.images[k].name;
}

// With room for only some of a plane's photos, the next plane that shares them first projects
// the views whose photos are still cached: it decodes only the others (asked in the same order
// both times, the cache evicted each photo just before it was asked for again, and every photo
// was decoded twice). The projections are the same.
TEST(ProjectedImageTest, APlaneSharingPhotosTakesTheCachedOnesFirst) {
  const SynthPlaneScene s(test::SmallPreset("facade", 320, 240, 6), -Eigen::Vector3d::UnitY());
  ASSERT_TRUE(s.plane);
  const Scene& scene = s.scene;
  const RayCaster occluders(*scene.mesh);
  const double diagonal = scene.mesh->Bounds().Diagonal();
  PhotoCache everything(scene, size_t(1) << 30);
  const PlaneCandidates reference =
      FindCandidates(*s.plane, scene, {}, occluders, diagonal, &everything, ViewOptions());
  const size_t n = reference.images.size();
  ASSERT_GE(n, 4u);
  size_t photo_bytes = 0;
  for (const ProjectedImage& p : reference.images)
    photo_bytes = std::max(photo_bytes, size_t(320 / p.reduction) * (240 / p.reduction) * 3);
  const size_t kept = n / 2;
  PhotoCache photos(scene, kept * photo_bytes);
  tbb::task_arena one_thread(1);  // the order of the asks, not a race, decides
  one_thread.execute([&] {
    for (int pass = 0; pass < 2; ++pass) {
      const PlaneCandidates c =
          FindCandidates(*s.plane, scene, {}, occluders, diagonal, &photos, ViewOptions());
      ASSERT_EQ(c.images.size(), n);
      for (size_t k = 0; k < n; ++k)
        EXPECT_EQ(cv::norm(c.images[k].image, reference.images[k].image, cv::NORM_INF), 0);
    }
  });
  EXPECT_EQ(photos.decodes(), 2 * n - kept);
}

// Bounded memory: a candidate holds the bounding box of what it sees, not the whole raster; the
// ground of a building, each photo seeing a part of it, shows it. Projected over the whole
// raster (for stitching), a candidate gives the same texels inside that box, and its masks
// nothing outside it.
TEST(ProjectedImageTest, CandidatesHoldWhatTheySeeAndReprojectToTheSame) {
  const SynthPlaneScene s(test::SmallPreset("building", 400, 300, 16), Eigen::Vector3d::UnitZ());
  ASSERT_TRUE(s.plane);
  const Scene& scene = s.scene;
  const Plane* ground = s.plane;
  const RayCaster occluders(*scene.mesh);
  PhotoCache photos(scene, 1 << 30);
  PlaneCandidates c = FindCandidates(*ground, scene, {}, occluders, scene.mesh->Bounds().Diagonal(),
                                     &photos, ViewOptions());
  ASSERT_GE(c.images.size(), 4u);
  const cv::Rect whole(0, 0, c.raster.width, c.raster.height);
  double held = 0;
  for (ProjectedImage& p : c.images) {
    const cv::Rect roi = p.Roi();
    ASSERT_EQ((roi & whole), roi) << p.name;
    ASSERT_EQ(p.image.size(), roi.size());
    ASSERT_EQ(p.Grazing().size(), roi.size());
    held += double(roi.area()) / whole.area();
    // The mask reaches no border of the box it is held in, but where the raster ends.
    const cv::Rect seen = cv::boundingRect(p.Grazing()) + roi.tl();
    EXPECT_TRUE(seen.x - roi.x >= 4 || roi.x == 0) << p.name;
    EXPECT_TRUE(roi.br().x - seen.br().x >= 4 || roi.br().x == whole.width) << p.name;
    const cv::Mat image = p.image.clone(), mask = p.mask.clone();
    ProjectOverRaster(&p, c, &photos);
    ASSERT_EQ(p.image.size(), whole.size());
    EXPECT_EQ(cv::norm(p.image(roi), image, cv::NORM_INF), 0) << p.name;
    EXPECT_EQ(cv::countNonZero(p.mask(roi) != mask), 0) << p.name;
    EXPECT_EQ(cv::countNonZero(p.mask), cv::countNonZero(mask)) << p.name;  // none outside
    EXPECT_EQ(cv::countNonZero(p.mask & ~p.frame), 0) << p.name;  // seen texels in the photo
    EXPECT_GE(cv::countNonZero(p.frame), cv::countNonZero(p.mask)) << p.name;
  }
  // Together the candidates hold well under a whole raster each.
  EXPECT_LT(held / c.images.size(), 0.8);
}

// A candidate holds its grazing mask only where it adds texels to its mask (one byte a texel
// of each of a wall's candidates otherwise); Grazing() is then the mask itself.
TEST(ProjectedImageTest, GrazingIsHeldOnlyWhereItAddsToTheMask) {
  const SynthPlaneScene s(test::SmallPreset("building", 400, 300, 16), Eigen::Vector3d::UnitZ());
  const Scene& scene = s.scene;
  const RayCaster occluders(*scene.mesh);
  PhotoCache photos(scene, 1 << 30);
  int held = 0, not_held = 0;
  for (const Plane& plane : s.planes) {
    const PlaneCandidates c = FindCandidates(
        plane, scene, {}, occluders, scene.mesh->Bounds().Diagonal(), &photos, ViewOptions());
    for (const ProjectedImage& p : c.images) {
      ASSERT_EQ(p.Grazing().size(), p.mask.size()) << p.name;
      EXPECT_EQ(cv::countNonZero(p.mask & ~p.Grazing()), 0) << p.name;
      if (p.grazing.empty()) {
        ++not_held;
      } else {
        ++held;
        EXPECT_GT(cv::countNonZero(p.grazing & ~p.mask), 0) << p.name;
      }
    }
  }
  EXPECT_GT(held, 0);      // photos that see a plane at 75-88 degrees
  EXPECT_GT(not_held, 0);  // photos that see all they see of a plane within 75 degrees
}

}  // namespace
}  // namespace twintex
