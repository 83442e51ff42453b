// twintex texture end to end on a small synthetic building.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_util.h"
#include "twintex/io/model_io.h"
#include "twintex/synth/synth_scene.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

class TextureCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    synth::SynthOptions o = test::SmallPreset("building", 400, 300, 16);
    o.holdout_fraction = 0.125;
    WriteSynthScene(o, *dir_ / "scene");
  }
  static void TearDownTestSuite() { delete dir_; }
  static test::TempDir* dir_;
};
test::TempDir* TextureCliTest::dir_ = nullptr;

TEST_F(TextureCliTest, TexturesTheBuildingWithinTheIssueLimits) {
  const fs::path scene = *dir_ / "scene", out = *dir_ / "out";
  const auto r = test::RunCli("texture " + scene.string() + " --exclude-views " + (scene / "holdout.txt").string() +
                              " --out " + out.string() + " --debug");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"model.obj", "model.mtl", "model_atlas_0.png", "model.glb", "report.json",
                        "debug/plane_000_selection.png", "debug/plane_000_occluders.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto report = nlohmann::json::parse(test::ReadText(out / "report.json"));
  const std::string holdout = test::ReadText(scene / "holdout.txt");
  double seen = 0, covered = 0;
  for (const auto& p : report["planes"]) {
    seen += p["area"].get<double>() * p["coverage_candidates"].get<double>();
    covered += p["area"].get<double>() * p["coverage_selected"].get<double>();
    for (const auto& s : p.value("selected", nlohmann::json::array()))
      EXPECT_EQ(holdout.find(s["view"].get<std::string>()), std::string::npos) << "held-out view used";
  }
  EXPECT_GE(covered / seen, 0.97);                       // #4 acceptance: coverage
  EXPECT_LE(report["mean_selected_views"].get<double>(), 6.0);  // #4 acceptance: views per plane
  EXPECT_GT(report["planes"].size(), 15u);
  // The GLB reads back textured; eval runs on it.
  const TexturedModel m = ReadGlb(out / "model.glb");
  EXPECT_FALSE(m.atlases.empty());
  const auto e = test::RunCli("eval " + scene.string() + " --model " + (out / "model.glb").string() +
                              " --holdout " + (scene / "holdout.txt").string());
  EXPECT_EQ(e.exit_code, 0) << e.err;
}

TEST_F(TextureCliTest, SinglePlaneAndBadInputs) {
  const fs::path scene = *dir_ / "scene";
  auto r = test::RunCli("texture " + scene.string() + " --plane 3 --out " + (*dir_ / "one").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = nlohmann::json::parse(test::ReadText(*dir_ / "one" / "report.json"));
  ASSERT_EQ(report["planes"].size(), 1u);
  EXPECT_EQ(report["planes"][0]["id"], 3);
  r = test::RunCli("texture " + scene.string() + " --plane 999 --out " + (*dir_ / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(*dir_ / "bad"));
  test::WriteText(*dir_ / "bad.yaml", "select:\n  tau: 2\n");
  r = test::RunCli("texture " + scene.string() + " --config " + (*dir_ / "bad.yaml").string() + " --out " +
                   (*dir_ / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("select.tau"), std::string::npos) << r.err;
  test::WriteText(*dir_ / "ex.txt", "nope.jpg\n");
  r = test::RunCli("texture " + scene.string() + " --exclude-views " + (*dir_ / "ex.txt").string() + " --out " +
                   (*dir_ / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(*dir_ / "bad"));
}

TEST_F(TextureCliTest, StagesRunSeparatelyAndResume) {
  const fs::path scene = *dir_ / "scene", out = *dir_ / "staged";
  auto r = test::RunCli("texture " + scene.string() + " --stages views --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "work" / "plane_0000_result.json"));
  EXPECT_FALSE(fs::exists(out / "model.glb"));  // no model before the atlas stage
  r = test::RunCli("texture " + scene.string() + " --stages atlas --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "model.glb"));
  auto report = nlohmann::json::parse(test::ReadText(out / "report.json"));
  EXPECT_EQ(report["planes_reused_from_work"], report["planes"].size());
  EXPECT_EQ(report["photo_decodes"], 0);
  // Resume after losing one plane's result: only that plane is recomputed.
  fs::remove(out / "work" / "plane_0002_result.json");
  r = test::RunCli("texture " + scene.string() + " --overwrite --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  report = nlohmann::json::parse(test::ReadText(out / "report.json"));
  EXPECT_EQ(report["planes_reused_from_work"].get<size_t>() + 1, report["planes"].size());
  // Another configuration invalidates the cache; the atlas stage then refuses.
  test::WriteText(*dir_ / "other.yaml", "select:\n  tau: 0.05\n");
  r = test::RunCli("texture " + scene.string() + " --stages atlas --config " + (*dir_ / "other.yaml").string() +
                   " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("run --stages views first"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace twintex

namespace twintex {
namespace {

// stitch.enabled: false gives #4's overlay; the default stitches and reports each plane's
// figures (§5.2) and the debug pictures of Figs. 9-10.
TEST_F(TextureCliTest, StitchingCanBeSwitchedOffAndReportsItsFigures) {
  const fs::path scene = *dir_ / "scene";
  test::WriteText(*dir_ / "nostitch.yaml", "stitch:\n  enabled: false\n");
  auto r = test::RunCli("texture " + scene.string() + " --config " + (*dir_ / "nostitch.yaml").string() + " --out " +
                        (*dir_ / "overlay").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunCli("texture " + scene.string() + " --plane 1 --debug --out " + (*dir_ / "stitched").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto overlay = nlohmann::json::parse(test::ReadText(*dir_ / "overlay" / "report.json"));
  for (const auto& p : overlay["planes"]) EXPECT_FALSE(p.contains("stitch"));
  const auto stitched = nlohmann::json::parse(test::ReadText(*dir_ / "stitched" / "report.json"));
  ASSERT_EQ(stitched["planes"].size(), 1u);
  const auto& s = stitched["planes"][0]["stitch"];
  ASSERT_TRUE(s.contains("fallback"));
  if (s["fallback"].is_null()) {
    ASSERT_FALSE(s["images"].empty());
    for (const auto& im : s["images"]) {
      EXPECT_GT(im["segments"].get<int>(), 0);
      EXPECT_LE(im["energy_after"].get<double>(), im["energy_before"].get<double>() + 1e-9);
    }
    EXPECT_TRUE(fs::exists(*dir_ / "stitched" / "debug" / "plane_001_image_1_lols.png"));
    EXPECT_TRUE(fs::exists(*dir_ / "stitched" / "debug" / "plane_001_image_1_mesh_after.png"));
  }
  // The two runs texture the same planes with the same selections.
  ASSERT_GT(overlay["planes"].size(), 1u);
  EXPECT_EQ(overlay["planes"][1]["selected"].size(), stitched["planes"][0]["selected"].size());
  // A bad value is refused with the file named.
  test::WriteText(*dir_ / "badstitch.yaml", "lines:\n  detector: hough\n");
  r = test::RunCli("texture " + scene.string() + " --config " + (*dir_ / "badstitch.yaml").string() + " --out " +
                   (*dir_ / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("badstitch.yaml"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(*dir_ / "bad" / "model.glb"));
}

}  // namespace
}  // namespace twintex
