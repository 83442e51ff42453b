#include "twintex/eval/evaluate.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "test_util.h"
#include "twintex/io/mesh_io.h"
#include "twintex/io/model_io.h"
#include "twintex/synth/procedural_texture.h"
#include "twintex/synth/synth_scene.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

TEST(LineAlignmentTest, MeasuresAKnownShift) {
  std::mt19937 rng(5);
  const cv::Mat truth = synth::PaintFacade(synth::MakeFacadeLayout(12, 9, 3, true, rng), 0.02, 4);
  const cv::Mat mask(truth.size(), CV_8UC1, cv::Scalar(255));
  EXPECT_NEAR(LineAlignmentError(truth, truth, mask), 0.0, 1e-9);
  auto shifted_error = [&](int shift) {
    cv::Mat shifted(truth.size(), truth.type(), cv::Scalar::all(0));
    truth(cv::Rect(0, 0, truth.cols - shift, truth.rows))
        .copyTo(shifted(cv::Rect(shift, 0, truth.cols - shift, truth.rows)));
    return LineAlignmentError(truth, shifted, mask);
  };
  // Vertical edges move by the shift, horizontal ones not at all: between 0 and the shift,
  // growing with it.
  const double e1 = shifted_error(1), e3 = shifted_error(3);
  EXPECT_GT(e1, 0.2);
  EXPECT_GT(e3, 2 * e1);
  EXPECT_LT(e3, 3.0);
  const cv::Mat blank(truth.size(), truth.type(), cv::Scalar::all(0));
  EXPECT_NEAR(LineAlignmentError(truth, blank, mask, 10), 10.0, 1e-9);  // capped
}

class EvalCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    out_dir_ = new test::TempDir();
    synth::SynthOptions o = test::SmallPreset("facade", 240, 180, 8);
    o.holdout_fraction = 0.25;
    WriteSynthScene(o, dir_->path());
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete out_dir_;
  }
  static nlohmann::json Eval(const fs::path& model) {
    const fs::path out = *out_dir_ / "metrics.json";  // outside the scene, which is an input
    const auto r = test::RunCli("eval " + dir_->path().string() + " --model " + model.string() +
                                " --holdout " + (*dir_ / "holdout.txt").string() + " --gt " +
                                (*dir_ / "gt").string() + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("LPIPS"), std::string::npos);
    return nlohmann::json::parse(test::ReadText(out));
  }
  static test::TempDir* dir_;
  static test::TempDir* out_dir_;
};
test::TempDir* EvalCliTest::dir_ = nullptr;
test::TempDir* EvalCliTest::out_dir_ = nullptr;

TEST_F(EvalCliTest, OracleBeatsShiftedBeatsUntextured) {
  const fs::path oracle = *dir_ / "gt" / "oracle.glb";
  const nlohmann::json best = Eval(oracle);
  ASSERT_EQ(best["views"].size(), 2u);
  EXPECT_GT(best["mean"]["textured_fraction"].get<double>(), 0.99);
  EXPECT_GT(best["planes_mean"]["ssim"].get<double>(), 0.99);
  EXPECT_LT(best["planes_mean"]["line_error_texels"].get<double>(), 0.1);
  // Over the texels an input photo sees (gt/ seen masks), the oracle's edges are where they are.
  EXPECT_LT(best["planes_mean"]["seen"]["edge_shift_output_texels"].get<double>(), 0.1);
  EXPECT_GT(best["planes"][0]["seen_fraction"].get<double>(), 0.0);
  // Walls are facades, the ground is not; the facade mean is over the walls.
  size_t walls = 0;
  for (const auto& p : best["planes"]) {
    const std::string name = p["plane"];
    if (name.find("wall") != std::string::npos) {
      EXPECT_TRUE(p["facade"].get<bool>()) << name;
      ++walls;
    }
    if (name.find("ground") != std::string::npos) {
      EXPECT_FALSE(p["facade"].get<bool>()) << name;
    }
  }
  EXPECT_GT(walls, 0u);
  EXPECT_EQ(best["facades_mean"]["planes"].get<size_t>(), walls);

  // The same model with every texture shifted by 4 texels.
  TexturedModel shifted = ReadGlb(oracle);
  for (auto& uv : shifted.mesh.texcoords) uv.x() += 4.0 / shifted.atlases[0].cols;
  WriteGlb(*dir_ / "shifted.glb", shifted);
  const nlohmann::json worse = Eval(*dir_ / "shifted.glb");
  EXPECT_LT(worse["planes_mean"]["ssim"].get<double>(), best["planes_mean"]["ssim"].get<double>());
  EXPECT_LT(worse["mean"]["ssim"].get<double>(), best["mean"]["ssim"].get<double>());
  EXPECT_GT(worse["planes_mean"]["line_error_texels"].get<double>(), 1.0);

  // The bare proxy: nothing textured, counted as black.
  TexturedModel bare;
  bare.mesh = ReadMesh(*dir_ / "proxy.ply");
  WriteGlb(*dir_ / "bare.glb", bare);
  const nlohmann::json none = Eval(*dir_ / "bare.glb");
  EXPECT_LT(none["mean"]["textured_fraction"].get<double>(), 0.01);
  EXPECT_LT(none["mean"]["psnr"].get<double>(), worse["mean"]["psnr"].get<double>());
  EXPECT_TRUE(none["views"][0]["lpips"].is_null());
}

TEST_F(EvalCliTest, BadInputs) {
  auto r = test::RunCli("eval " + dir_->path().string() + " --model " +
                        (*dir_ / "gt/oracle.glb").string() + " --views 9999.jpg");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("view '9999.jpg' is not in the scene"), std::string::npos) << r.err;
  r = test::RunCli("eval " + dir_->path().string() + " --model " + (*dir_ / "nope.glb").string() +
                   " --views 0000.jpg");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nope.glb"), std::string::npos) << r.err;
  r = test::RunCli("eval " + dir_->path().string() + " --model " +
                   (*dir_ / "gt/oracle.glb").string() + " --views 0000.jpg --lpips " +
                   (*dir_ / "lpips.pt").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("LPIPS"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace twintex

namespace twintex {
namespace {

// The edge shift measures how far the same edges moved: the texture itself gives 0, the texture
// shifted sideways by 3 texels gives more than 0.8 and at most 3 (its horizontal edges still
// coincide), and a blank output finds none.
TEST(EdgeDisplacementTest, MeasuresTheShiftOfTheSameEdges) {
  cv::Mat truth(200, 300, CV_8UC3, cv::Scalar(90, 110, 130));
  for (int k = 0; k < 5; ++k)
    cv::rectangle(truth, cv::Rect(20 + 55 * k, 40, 30, 60), cv::Scalar(40, 40, 60), cv::FILLED);
  const cv::Mat mask(truth.size(), CV_8UC1, cv::Scalar(255));
  double found = 0;
  EXPECT_NEAR(EdgeDisplacement(truth, truth, mask, 5, &found), 0, 1e-9);
  EXPECT_NEAR(found, 1, 1e-9);
  cv::Mat shifted(truth.size(), truth.type(), cv::Scalar(90, 110, 130));
  truth(cv::Rect(0, 0, 297, 200)).copyTo(shifted(cv::Rect(3, 0, 297, 200)));
  const double shift = EdgeDisplacement(truth, shifted, mask, 5, &found);
  EXPECT_GT(found, 0.9);
  EXPECT_GT(shift, 0.8);
  EXPECT_LT(shift, 3.01);
  const cv::Mat blank(truth.size(), truth.type(), cv::Scalar(90, 110, 130));
  EXPECT_TRUE(std::isnan(EdgeDisplacement(truth, blank, mask, 5, &found)));
  EXPECT_NEAR(found, 0, 1e-9);
}

// Pooled over edges, a plane counts by the edge texels found there, and the shift is in each
// plane's output texels: 2 on 300 edges and 3 on 100 give (600 + 300) / 400.
TEST(EdgeDisplacementTest, PooledShiftWeightsPlanesByTheirEdges) {
  PlaneMetrics a, b, none;
  a.edges.texels = 1.0, a.gt_texel = 1, a.output_texel = 0.5, a.edges.texels_found = 300;
  b.edges.texels = 3.0, b.gt_texel = 1, b.output_texel = 1, b.edges.texels_found = 100;
  none.edges.texels = std::numeric_limits<double>::quiet_NaN(), none.gt_texel = 1,
  none.output_texel = 1;
  EXPECT_NEAR(PooledEdgeShiftOutputTexels({a, b, none}), 2.25, 1e-12);
  EXPECT_TRUE(std::isnan(PooledEdgeShiftOutputTexels({none})));
}

}  // namespace
}  // namespace twintex

namespace twintex {
namespace {

// The held-out photos' long straight edges in the render: the oracle's lines are found and
// straight; breaking every chart of the texture with a step of a few texels half way across
// (what a seam between two misaligned photos does) leaves fewer of them straight.
TEST(HeldOutLinesTest, AStepInTheTextureBreaksThePhotosLines) {
  test::TempDir dir, out;
  synth::SynthOptions o = test::SmallPreset("facade", 800, 600, 6);
  o.holdout_fraction = 0.34;
  WriteSynthScene(o, dir.path());
  auto eval = [&](const fs::path& model) {
    const auto r =
        test::RunCli("eval " + dir.path().string() + " --model " + model.string() + " --holdout " +
                     (dir / "holdout.txt").string() + " --out " + (out / "m.json").string());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("held-out photos' straight long lines"), std::string::npos) << r.out;
    return nlohmann::json::parse(test::ReadText(out / "m.json"))["held_out_lines"];
  };
  const fs::path oracle = dir / "gt" / "oracle.glb";
  const nlohmann::json best = eval(oracle);
  ASSERT_GE(best["truth_lines"].get<int>(), 3) << best.dump();
  EXPECT_GE(best["lines"].get<int>(), best["truth_lines"].get<int>() / 2) << best.dump();
  EXPECT_GT(best["straight_fraction"].get<double>(), 0.8) << best.dump();
  EXPECT_DOUBLE_EQ(best["straight_within_px"].get<double>(), 0.5);

  TexturedModel stepped = ReadGlb(oracle);
  for (cv::Mat& atlas : stepped.atlases) {
    const int half = atlas.cols / 2, step = 8;
    const cv::Mat right = atlas(cv::Rect(half, 0, atlas.cols - half, atlas.rows)).clone();
    right(cv::Rect(0, 0, right.cols, right.rows - step))
        .copyTo(atlas(cv::Rect(half, step, right.cols, right.rows - step)));
  }
  WriteGlb(dir / "stepped.glb", stepped);
  const nlohmann::json worse = eval(dir / "stepped.glb");
  EXPECT_EQ(worse["truth_lines"], best["truth_lines"]);  // the photos' lines, not the model's
  EXPECT_LT(worse["lines"].get<double>() * worse["straight_fraction"].get<double>(),
            0.8 * best["lines"].get<double>() * best["straight_fraction"].get<double>())
      << best.dump() << "\n"
      << worse.dump();
}

}  // namespace
}  // namespace twintex
