#include "twintex/pipeline/facade_dataset.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "test_util.h"
#include "twintex/synth/synth_scene.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

TEST(FacadeDatasetTest, FiltersDropBlurVegetationAndSky) {
  const FacadeDatasetOptions o;
  const cv::Mat facade = test::LatticeFacade(128, 128);
  EXPECT_EQ(RejectCrop(ScoreCrop(facade), o), "") << ScoreCrop(facade).sharpness;
  cv::Mat blurred;
  cv::GaussianBlur(facade, blurred, cv::Size(0, 0), 8);
  EXPECT_EQ(RejectCrop(ScoreCrop(blurred), o), "blurry");
  // Foliage: green-dominant, textured.
  cv::Mat leaves(128, 128, CV_8UC3);
  cv::randu(leaves, cv::Scalar(20, 90, 30), cv::Scalar(70, 200, 90));
  EXPECT_EQ(RejectCrop(ScoreCrop(leaves), o), "vegetation");
  EXPECT_GT(ScoreCrop(leaves).vegetation, 0.9);
  // Half smooth sky over a sharp facade: sharp enough, too much sky.
  cv::Mat sky = facade.clone();
  sky(cv::Rect(0, 0, 128, 64)).setTo(cv::Scalar(235, 200, 170));
  EXPECT_EQ(RejectCrop(ScoreCrop(sky), o), "sky");
  EXPECT_NEAR(ScoreCrop(sky).sky, 0.5, 0.05);
  EXPECT_LT(ScoreCrop(facade).sky, 0.01);
  EXPECT_LT(ScoreCrop(facade).vegetation, 0.01);
}

TEST(FacadeDatasetTest, CropsOfWhatTheTrainingPhotosSee) {
  test::TempDir dir;
  synth::SynthOptions so = test::SmallPreset("building", 400, 300, 12);
  so.holdout_fraction = 0.25;
  synth::WriteSynthScene(so, dir / "scene");
  const fs::path out = dir / "set";
  const test::CommandResult r = test::RunCli("dataset --scene " + (dir / "scene").string() +
                                             " --out " + out.string() + " --size 32");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto manifest = nlohmann::json::parse(test::ReadText(out / "manifest.json"));
  ASSERT_GE(manifest["crops"].size(), 5u) << manifest["dropped"].dump();
  std::set<std::string> holdout;
  {
    std::istringstream in(test::ReadText(dir / "scene" / "holdout.txt"));
    for (std::string line; std::getline(in, line);)
      if (!line.empty()) holdout.insert(line);
  }
  ASSERT_FALSE(holdout.empty());
  std::set<int> planes;
  for (const auto& c : manifest["crops"]) {
    EXPECT_EQ(holdout.count(c["view"].get<std::string>()), 0u) << "a held-out photo was used";
    const cv::Mat crop = cv::imread((out / c["file"].get<std::string>()).string());
    ASSERT_EQ(crop.size(), cv::Size(32, 32)) << c["file"];
    EXPECT_LE(c["angle_deg"].get<double>(), 60.0);
    EXPECT_GE(c["sharpness"].get<double>(), 30.0);
    // Seen whole: no black texels of an unseen part.
    cv::Mat gray;
    cv::cvtColor(crop, gray, cv::COLOR_BGR2GRAY);
    EXPECT_GE(cv::countNonZero(gray > 0), 0.98 * 32 * 32) << c["file"];
    planes.insert(c["plane"].get<int>());
  }
  EXPECT_GE(planes.size(), 2u);
  // The output is committed whole; a second run into it needs --overwrite.
  EXPECT_EQ(test::RunCli("dataset --scene " + (dir / "scene").string() + " --out " + out.string() +
                         " --size 32")
                .exit_code,
            2);
  EXPECT_EQ(test::RunCli("dataset --scene " + (dir / "scene").string() + " --out " +
                         (dir / "scene" / "inside").string())
                .exit_code,
            2);
}

}  // namespace
}  // namespace twintex
