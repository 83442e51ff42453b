#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "test_util.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

// A striped facade image and a mask with a black square (the part to fill).
void WriteInputs(const test::TempDir& dir, cv::Size mask_size = {160, 120}) {
  cv::Mat img(120, 160, CV_8UC3, cv::Scalar(150, 170, 190));
  for (int x = 8; x < 160; x += 32)
    cv::rectangle(img, cv::Rect(x, 20, 14, 80), cv::Scalar(60, 50, 40), cv::FILLED);
  cv::imwrite((dir / "facade.png").string(), img);
  cv::Mat mask(mask_size, CV_8UC1, cv::Scalar(255));
  cv::rectangle(mask, cv::Rect(50, 30, 50, 50), cv::Scalar(0), cv::FILLED);
  cv::imwrite((dir / "mask.png").string(), mask);
}

TEST(InpaintCliTest, FillsTheMaskAndKeepsTheRest) {
  test::TempDir dir;
  WriteInputs(dir);
  for (const std::string backend : {"structure", "telea"}) {
    const fs::path out = dir / (backend + ".png");
    const auto r = test::RunCli("-q inpaint --image " + (dir / "facade.png").string() + " --mask " +
                                (dir / "mask.png").string() + " --out " + out.string() +
                                " --backend " + backend);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const cv::Mat in = cv::imread((dir / "facade.png").string()), res = cv::imread(out.string());
    const cv::Mat mask = cv::imread((dir / "mask.png").string(), cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(res.size(), in.size());
    cv::Mat diff;
    cv::absdiff(in, res, diff);
    cv::Mat keep = mask >= 128, moved;
    cv::transform(diff, moved, cv::Matx13f(1, 1, 1));
    EXPECT_EQ(cv::countNonZero((moved > 0) & keep), 0) << backend;
  }
  // No temporary file left beside the outputs.
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos);
}

TEST(InpaintCliTest, BadInputEndsWithOneLineNamingTheFile) {
  test::TempDir dir;
  WriteInputs(dir, {80, 60});  // the mask's size differs
  const fs::path out = dir / "out.png";
  auto r = test::RunCli("inpaint --image " + (dir / "facade.png").string() + " --mask " +
                        (dir / "mask.png").string() + " --out " + out.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("mask.png"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("80x60"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = test::RunCli("inpaint --image " + (dir / "missing.png").string() + " --mask " +
                   (dir / "mask.png").string() + " --out " + out.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("missing.png"), std::string::npos) << r.err;
  r = test::RunCli("inpaint --image " + (dir / "facade.png").string() + " --mask " +
                   (dir / "mask.png").string() + " --out " + out.string() + " --backend magic");
  EXPECT_NE(r.exit_code, 0);
}

}  // namespace
}  // namespace twintex
