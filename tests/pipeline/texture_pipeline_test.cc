#include "twintex/pipeline/texture_pipeline.h"

#include <gtest/gtest.h>

#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "test_util.h"
#include "twintex/eval/image_metrics.h"
#include "twintex/inpaint/mmrp.h"
#include "twintex/scene/scene_loader.h"
#include "twintex/synth/synth_scene.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

bool SameBytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         (a.empty() || cv::countNonZero(cv::Mat(a != b).reshape(1)) == 0);
}

// The index of the largest vertical plane (planes.size() when there is none).
size_t LargestWall(const PreparedScene& prepared) {
  size_t wall = prepared.planes.size();
  for (size_t i = 0; i < prepared.planes.size(); ++i)
    if (std::abs(prepared.planes[i].normal.z()) < 0.1 &&
        (wall == prepared.planes.size() || prepared.planes[i].area > prepared.planes[wall].area))
      wall = i;
  return wall;
}

class TexturePipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    synth::SynthOptions o = test::SmallPreset("building", 320, 240, 12);
    o.holdout_fraction = 0;
    WriteSynthScene(o, dir_->path());
  }
  static void TearDownTestSuite() { delete dir_; }
  static test::TempDir* dir_;
};
test::TempDir* TexturePipelineTest::dir_ = nullptr;

// One plane textured alone, by the library step the CLI runs for each plane: the largest wall
// is photo-textured with the §4 selection and §5 reports, and the result depends on nothing but
// the plane (the same bytes alone, again, and after another plane shared the photo cache).
TEST_F(TexturePipelineTest, APlaneTexturedAloneIsDeterministic) {
  Scene scene = LoadScene(ResolveSceneFolder(dir_->path()));
  const TextureConfig config;
  PreparedScene prepared =
      PrepareScene(scene, nullptr, std::vector<bool>(scene.views.size(), false), config);
  ASSERT_GT(prepared.planes.size(), 5u);
  EXPECT_EQ(prepared.view_options.margin_fraction, config.stitch.margin_fraction);
  const size_t wall = LargestWall(prepared);
  ASSERT_LT(wall, prepared.planes.size());
  PhotoCache photos(scene, size_t(512) << 20);
  RefineScenePoses(&scene, &prepared, &photos, config);
  const PlaneResult first = TexturePlane(prepared, wall, config, &photos);
  ASSERT_TRUE(first.photo_textured());
  EXPECT_EQ(first.report["id"], prepared.planes[wall].id);
  ASSERT_TRUE(first.report.contains("selected"));
  EXPECT_FALSE(first.report["selected"].empty());
  EXPECT_TRUE(first.report.contains("stitch"));
  // The guard judged the warps before any composition.
  EXPECT_TRUE(first.report["stitch"].contains("guard_on_warps"));
  EXPECT_GT(first.report["photo_textured_fraction"].get<double>(), 0.9);
  EXPECT_EQ(first.texture.image.cols, first.report["texture_size"][0].get<int>());
  EXPECT_EQ(first.texture.image.rows, first.report["texture_size"][1].get<int>());

  const PlaneResult again = TexturePlane(prepared, wall, config, &photos);
  EXPECT_TRUE(SameBytes(first.texture.image, again.texture.image));
  auto without_time = [](nlohmann::json j) {  // the steps' seconds differ, nothing else
    if (j.contains("inpaint")) j["inpaint"].erase("seconds");
    if (j.contains("stitch")) j["stitch"].erase("seconds");
    EXPECT_TRUE(j["seconds"].contains("candidates"));
    EXPECT_TRUE(j["seconds"].contains("stitch"));
    j.erase("seconds");
    return j.dump();
  };
  EXPECT_EQ(without_time(first.report), without_time(again.report));
  const size_t other = wall == 0 ? 1 : 0;
  TexturePlane(prepared, other, config, &photos);
  PhotoCache fresh(scene, size_t(512) << 20);
  const PlaneResult after = TexturePlane(prepared, wall, config, &fresh);
  EXPECT_TRUE(SameBytes(first.texture.image, after.texture.image));
  EXPECT_TRUE(SameBytes(first.texture.observed, after.texture.observed));
}

// A stitched plane replaces the blend that it would otherwise get: it is kept only where it
// also agrees better than that blend with the photos that did not give its texels, not only
// better than the frontal composition the guard first holds it against. herz-jesu-P8 without
// 0000 and 0004: a pillar seen by one selected photo passes the first guard (0.51 against 0.42)
// and scored 0.0012 under the blend on those two held-out photos.
TEST(TexturePipelineRealTest, AStitchedPlaneIsKeptOnlyWhereItBeatsTheBlend) {
  const fs::path root = test::Dataset("herz-jesu-P8");
  if (root.empty()) GTEST_SKIP() << "../shared/datasets not present";
  Scene scene = LoadScene(ResolveSceneFolder(root));
  const TextureConfig config;
  ASSERT_EQ(config.select.compose, SelectOptions::Compose::kBlend);
  std::vector<bool> excluded(scene.views.size(), false);
  for (size_t i = 0; i < scene.views.size(); ++i)
    excluded[i] = scene.views[i].name == "0000.jpg" || scene.views[i].name == "0004.jpg";
  ASSERT_EQ(std::count(excluded.begin(), excluded.end(), true), 2);
  PreparedScene prepared = PrepareScene(scene, nullptr, excluded, config);
  PhotoCache photos(scene, size_t(1) << 30);
  RefineScenePoses(&scene, &prepared, &photos, config);
  int judged = 0, kept = 0;
  for (size_t i = 0; i < prepared.planes.size(); ++i) {
    const nlohmann::json r = TexturePlane(prepared, i, config, &photos).report;
    if (!r.contains("stitch") || !r["stitch"].contains("guard")) continue;
    if (r["stitch"]["guard"]["kept"] != "stitched") {
      EXPECT_FALSE(r["stitched"].get<bool>()) << "plane " << i;
      continue;
    }
    ++judged;
    ASSERT_TRUE(r["stitch"].contains("guard_on_blend")) << "plane " << i;
    const nlohmann::json& blend = r["stitch"]["guard_on_blend"];
    const bool beats_blend =
        blend["ncc_stitched"].get<double>() >
            blend["ncc_overlay"].get<double>() + config.stitch.guard.min_gain &&
        blend["texels"].get<int>() >= config.stitch.guard.min_texels;
    EXPECT_EQ(r["stitched"].get<bool>(), beats_blend) << "plane " << i;
    kept += r["stitched"].get<bool>();
  }
  std::printf("%d planes passed the first guard, %d kept against the blend\n", judged, kept);
  EXPECT_GT(judged, 0);
  EXPECT_LT(kept, judged);
}

// Under a memory cap that holds the plane's overlay but not stitching's buffers, the plane is
// left unstitched at its own texel (not coarsened), and its texture is then exactly the one
// stitching off gives.
TEST_F(TexturePipelineTest, AMemoryCapLeavesStitchingOutBeforeCoarseningTheTexel) {
  Scene scene = LoadScene(ResolveSceneFolder(dir_->path()));
  const TextureConfig config;
  PreparedScene prepared =
      PrepareScene(scene, nullptr, std::vector<bool>(scene.views.size(), false), config);
  EXPECT_TRUE(prepared.view_options.stitching);
  const size_t wall = LargestWall(prepared);
  ASSERT_LT(wall, prepared.planes.size());
  PhotoCache photos(scene, size_t(512) << 20);
  RefineScenePoses(&scene, &prepared, &photos, config);
  // A texel four times finer than the wall's own: megabytes of working set, not kilobytes.
  prepared.view_options.texel_size =
      TexturePlane(prepared, wall, config, &photos).report["texel_size"].get<double>() / 4;
  const PlaneResult stitched = TexturePlane(prepared, wall, config, &photos);
  ASSERT_TRUE(stitched.report.contains("stitch"));
  EXPECT_FALSE(stitched.report.contains("stitch_skipped"));
  const double estimated_mb = stitched.report["estimated_memory_mb"].get<double>();
  ASSERT_GT(estimated_mb, 4.0);

  const int cap_mb = static_cast<int>(0.7 * estimated_mb);
  prepared.view_options.max_plane_memory_mb = cap_mb;
  const PlaneResult capped = TexturePlane(prepared, wall, config, &photos);
  EXPECT_EQ(capped.report.value("stitch_skipped", ""), "memory");
  EXPECT_EQ(capped.report["memory_cap_mb"], cap_mb);
  EXPECT_EQ(capped.report["texel_limited_by"], "");
  EXPECT_EQ(capped.report["texel_size"], stitched.report["texel_size"]);
  EXPECT_FALSE(capped.report.contains("stitch"));
  EXPECT_LE(capped.report["estimated_memory_mb"].get<double>(), cap_mb);

  TextureConfig off = config;
  off.stitch.enabled = false;
  const ViewOptions stitching = prepared.view_options;
  prepared.view_options.stitching = false;
  prepared.view_options.margin_fraction = 0;
  prepared.view_options.max_plane_memory_mb = config.views.max_plane_memory_mb;
  const PlaneResult overlay = TexturePlane(prepared, wall, off, &photos);
  EXPECT_FALSE(overlay.report.contains("stitch_skipped"));
  EXPECT_TRUE(SameBytes(capped.texture.image, overlay.texture.image));
  EXPECT_TRUE(SameBytes(capped.texture.observed, overlay.texture.observed));

  // Where even the overlay does not fit, the texel is coarsened (after the candidates are
  // thinned: below).
  prepared.view_options = stitching;
  prepared.view_options.max_plane_memory_mb = std::max(1, static_cast<int>(0.2 * estimated_mb));
  const PlaneResult coarse = TexturePlane(prepared, wall, config, &photos);
  EXPECT_EQ(coarse.report["texel_limited_by"], "memory");
  EXPECT_GT(coarse.report["texel_size"].get<double>(), stitched.report["texel_size"].get<double>());
}

// Where a plane's overlay does not fit its memory cap either (many photos see it), each
// visibility cell first keeps only its best candidates: the texel stays, the texels keep the
// view that frontal composing chose for them without the cap, and the blend of the views kept
// stays close to the blend of all.
TEST(TexturePipelineMemoryTest, AMemoryCapThinsTheCandidatesBeforeCoarseningTheTexel) {
  test::TempDir dir;
  synth::SynthOptions o = test::SmallPreset("building", 160, 120, 48);
  o.holdout_fraction = 0;
  WriteSynthScene(o, dir.path());
  Scene scene = LoadScene(ResolveSceneFolder(dir.path()));
  TextureConfig config;
  config.stitch.enabled = false;
  config.select.compose = SelectOptions::Compose::kFrontal;
  PreparedScene prepared =
      PrepareScene(scene, nullptr, std::vector<bool>(scene.views.size(), false), config);
  const size_t wall = LargestWall(prepared);
  ASSERT_LT(wall, prepared.planes.size());
  PhotoCache photos(scene, size_t(512) << 20);
  prepared.view_options.texel_size =
      TexturePlane(prepared, wall, config, &photos).report["texel_size"].get<double>() / 4;
  const PlaneResult overlay = TexturePlane(prepared, wall, config, &photos);
  ASSERT_GT(overlay.report["candidates"].get<int>(), 8);
  std::optional<PlaneResult> thinned;
  for (int cap = static_cast<int>(overlay.report["estimated_memory_mb"].get<double>()); cap >= 1;
       --cap) {
    prepared.view_options.max_plane_memory_mb = cap;
    PlaneResult r = TexturePlane(prepared, wall, config, &photos);
    if (r.report["texel_limited_by"] != "") break;
    if (r.report.contains("views_per_cell_limit")) {  // the tightest cap that thins, kept
      EXPECT_EQ(r.report["memory_cap_mb"], cap);
      EXPECT_LE(r.report["estimated_memory_mb"].get<double>(), cap);
      thinned = std::move(r);
    }
  }
  ASSERT_TRUE(thinned.has_value()) << "no cap thins the candidates before coarsening the texel";
  EXPECT_EQ(thinned->report["texel_size"], overlay.report["texel_size"]);
  EXPECT_LT(thinned->report["estimated_memory_mb"].get<double>(),
            overlay.report["estimated_memory_mb"].get<double>());
  ASSERT_EQ(thinned->texture.observed.size(), overlay.texture.observed.size());
  const cv::Mat both = thinned->texture.observed & overlay.texture.observed;
  EXPECT_GE(cv::countNonZero(both), 0.97 * cv::countNonZero(overlay.texture.observed));
  cv::Mat same;
  cv::compare(thinned->texture.image, overlay.texture.image, same, cv::CMP_EQ);
  cv::cvtColor(same, same, cv::COLOR_BGR2GRAY);
  // Ranked by resolution alone, 1.5 % of them took another view.
  EXPECT_GE(cv::countNonZero((same == 255) & both), 0.995 * cv::countNonZero(both));
  // The blend at the same cap, against the blend of every candidate.
  config.select.compose = SelectOptions::Compose::kBlend;
  prepared.view_options.max_plane_memory_mb = thinned->report["memory_cap_mb"].get<int>();
  const PlaneResult blend_thinned = TexturePlane(prepared, wall, config, &photos);
  EXPECT_EQ(blend_thinned.report["views_per_cell_limit"], thinned->report["views_per_cell_limit"]);
  prepared.view_options.max_plane_memory_mb = ViewOptions().max_plane_memory_mb;
  const PlaneResult blend = TexturePlane(prepared, wall, config, &photos);
  const cv::Mat blended = blend_thinned.texture.observed & blend.texture.observed;
  const double psnr = Psnr(blend_thinned.texture.image, blend.texture.image, blended);
  // Against one view per texel (the frontal composition) the blend differs by 19.7 dB here; the
  // thinned blend, of the 4 views a cell that weigh most, by 30.5 dB.
  const double frontal = Psnr(overlay.texture.image, blend.texture.image, blended);
  EXPECT_GE(psnr, frontal + 8) << "the thinned blend is " << psnr << " dB from the full one";
}

// inpaint.backend mmrp fills what no photo observed and nothing else: the same plane textured
// with the structure backend has the same observed texels, bytes and unobserved mask.
TEST_F(TexturePipelineTest, MmrpInpaintingFillsOnlyWhatNoPhotoObserved) {
  if (!MmrpAvailable()) GTEST_SKIP() << "built without libtorch";
  Scene scene = LoadScene(ResolveSceneFolder(dir_->path()));
  TextureConfig config;
  config.stitch.enabled = false;
  const PreparedScene prepared =
      PrepareScene(scene, nullptr, std::vector<bool>(scene.views.size(), false), config);
  PhotoCache photos(scene, size_t(512) << 20);
  for (size_t i = 0; i < prepared.planes.size(); ++i) {
    const PlaneResult structure = TexturePlane(prepared, i, config, &photos);
    if (!structure.photo_textured() || structure.report["inpaint"].value("filled_texels", 0) == 0)
      continue;
    TextureConfig with_mmrp = config;
    with_mmrp.inpaint.backend = InpaintBackend::kMmrp;
    with_mmrp.inpaint.mmrp.steps = 6, with_mmrp.inpaint.mmrp.jump_length = 2;
    with_mmrp.inpaint.mmrp.resamplings = 2;
    const PlaneResult mmrp = TexturePlane(prepared, i, with_mmrp, &photos);
    EXPECT_EQ(mmrp.report["inpaint"]["backend"], "mmrp");
    EXPECT_EQ(mmrp.report["inpaint"]["filled_texels"],
              structure.report["inpaint"]["filled_texels"]);
    EXPECT_GE(mmrp.report["inpaint"]["mmrp"]["windows"].get<int>(), 1);
    EXPECT_TRUE(SameBytes(mmrp.texture.inpainted, structure.texture.inpainted));
    const cv::Mat kept = mmrp.texture.inpainted == 0;
    cv::Mat a, b;
    mmrp.texture.image.copyTo(a, kept);
    structure.texture.image.copyTo(b, kept);
    EXPECT_TRUE(SameBytes(a, b)) << "changed a texel that was not inpainted";
    cv::Mat in_hole;
    cv::absdiff(mmrp.texture.image, structure.texture.image, in_hole);
    EXPECT_GT(cv::countNonZero(cv::Mat(in_hole.reshape(1) != 0)), 0);
    return;
  }
  GTEST_SKIP() << "no plane of the small building has unobserved texels";
}

// Texels of every plane of `prepared` whose photo (PlaneTexture::source) shows the moving car
// there: the texel's centre projects into the car, at least a pixel inside the silhouette of
// gt/masks (which synth grows by 2 px). `photo_texels` gets the photo-textured texels.
size_t TexelsFromCarPixels(const PreparedScene& prepared, const TextureConfig& config,
                           PhotoCache* photos, const fs::path& gt_masks, size_t* photo_texels) {
  const Scene& scene = *prepared.scene;
  std::map<std::string, size_t> index;
  std::vector<cv::Mat> car(scene.views.size());
  for (size_t k = 0; k < scene.views.size(); ++k) {
    index[scene.views[k].name] = k;
    const cv::Mat usable =
        cv::imread((gt_masks / (scene.views[k].name + ".png")).string(), cv::IMREAD_GRAYSCALE);
    EXPECT_FALSE(usable.empty()) << scene.views[k].name;
    cv::erode(usable == 0, car[k], cv::getStructuringElement(cv::MORPH_RECT, cv::Size(7, 7)));
  }
  size_t from_car = 0;
  *photo_texels = 0;
  for (size_t i = 0; i < prepared.planes.size(); ++i) {
    const PlaneResult r = TexturePlane(prepared, i, config, photos);
    if (!r.photo_textured()) continue;
    const PlaneTexture& t = r.texture;
    for (int y = 0; y < t.image.rows; ++y)
      for (int x = 0; x < t.image.cols; ++x) {
        const int j = t.source.at<int16_t>(y, x);
        if (j < 0 || !t.observed.at<uchar>(y, x)) continue;
        ++*photo_texels;
        const size_t k = index.at(r.report["candidate_views"][j]["view"].get<std::string>());
        const View& v = scene.views[k];
        const auto px = v.Project(scene.CameraOf(v), t.raster.TexelCenter(x, y));
        if (!px) continue;
        const int u = static_cast<int>(std::floor(px->x())), w = static_cast<int>(px->y());
        if (u >= 0 && w >= 0 && u < car[k].cols && w < car[k].rows && car[k].at<uchar>(w, u))
          ++from_car;
      }
  }
  return from_car;
}

// The moving car masked in every photo (gt/masks, as a segmentation gives them): no texel of
// any plane is taken from a car pixel, where without the masks some are.
TEST(TextureMasksTest, MaskedPixelsNeverReachTheTexture) {
  test::TempDir tmp;
  synth::SynthOptions o = test::SmallPreset("building", 480, 360, 16);
  o.holdout_fraction = 0;
  WriteSynthScene(o, tmp.path());
  TextureConfig config;
  SceneInput input = ResolveSceneFolder(tmp.path());
  size_t texels_unmasked = 0, texels_masked = 0, from_car_unmasked = 0, from_car_masked = 0;
  {
    Scene scene = LoadScene(input);
    PreparedScene prepared =
        PrepareScene(scene, nullptr, std::vector<bool>(scene.views.size(), false), config);
    PhotoCache photos(scene, size_t(512) << 20);
    RefineScenePoses(&scene, &prepared, &photos, config);
    from_car_unmasked =
        TexelsFromCarPixels(prepared, config, &photos, tmp / "gt" / "masks", &texels_unmasked);
  }
  input.masks = tmp / "gt" / "masks";
  Scene scene = LoadScene(input);
  ASSERT_FALSE(scene.views[0].mask_path.empty());
  PreparedScene prepared =
      PrepareScene(scene, nullptr, std::vector<bool>(scene.views.size(), false), config);
  PhotoCache photos(scene, size_t(512) << 20);
  RefineScenePoses(&scene, &prepared, &photos, config);
  from_car_masked =
      TexelsFromCarPixels(prepared, config, &photos, tmp / "gt" / "masks", &texels_masked);
  std::printf("texels from car pixels: %zu of %zu without masks, %zu of %zu with\n",
              from_car_unmasked, texels_unmasked, from_car_masked, texels_masked);
  EXPECT_GT(from_car_unmasked, 20u) << "the car must be in the unmasked texture for this to test";
  EXPECT_EQ(from_car_masked, 0u);
  EXPECT_GT(texels_masked, texels_unmasked * 9 / 10);  // the rest is still textured
}

// An excluded view is never a candidate of any plane.
TEST_F(TexturePipelineTest, ExcludedViewsAreNeverCandidates) {
  const Scene scene = LoadScene(ResolveSceneFolder(dir_->path()));
  TextureConfig config;
  config.stitch.enabled = false;
  config.inpaint_enabled = false;  // candidates are what this checks
  std::vector<bool> excluded(scene.views.size(), false);
  for (size_t i = 0; i < excluded.size(); i += 2) excluded[i] = true;
  const PreparedScene prepared = PrepareScene(scene, nullptr, excluded, config);
  EXPECT_EQ(prepared.view_options.margin_fraction, 0.0);  // no stitching, no margin
  PhotoCache photos(scene, size_t(512) << 20);
  size_t candidates = 0;
  for (size_t i = 0; i < prepared.planes.size(); ++i) {
    const PlaneResult r = TexturePlane(prepared, i, config, &photos);
    if (!r.report.contains("candidate_views")) continue;
    for (const auto& c : r.report.at("candidate_views")) {
      ++candidates;
      for (size_t v = 0; v < scene.views.size(); v += 2)
        EXPECT_NE(c.at("view").get<std::string>(), scene.views[v].name) << "plane " << i;
    }
  }
  EXPECT_GT(candidates, 0u);
}

}  // namespace
}  // namespace twintex
