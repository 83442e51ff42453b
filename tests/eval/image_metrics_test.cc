#include "twintex/eval/image_metrics.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "test_util.h"
#include "twintex/synth/procedural_texture.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

TEST(ImageMetricsTest, PsnrKnownValues) {
  cv::Mat a(40, 50, CV_8UC3, cv::Scalar(100, 100, 100)), b = a + cv::Scalar(1, 1, 1);
  EXPECT_NEAR(Psnr(a, b), 10 * std::log10(255.0 * 255.0), 1e-9);
  EXPECT_TRUE(std::isinf(Psnr(a, a)));
  // Only the masked pixels count.
  cv::Mat c = a.clone(), mask(40, 50, CV_8UC1, cv::Scalar(0));
  c(cv::Rect(0, 0, 10, 10)).setTo(cv::Scalar(0, 0, 0));
  mask(cv::Rect(20, 20, 10, 10)).setTo(255);
  EXPECT_TRUE(std::isinf(Psnr(a, c, mask)));
  EXPECT_LT(Psnr(a, c), 30);
}

TEST(ImageMetricsTest, SsimIsOneForIdenticalAndLowerForNoise) {
  cv::Mat a = synth::PaintFacade(
      [] {
        std::mt19937 rng(3);
        return synth::MakeFacadeLayout(12, 9, 3, true, rng);
      }(),
      0.03, 5);
  EXPECT_NEAR(Ssim(a, a), 1.0, 1e-12);
  cv::Mat noise(a.size(), CV_16SC3), noisy;
  cv::randn(noise, 0, 20);
  a.convertTo(noisy, CV_16SC3);
  noisy += noise;
  noisy.convertTo(noisy, CV_8UC3);
  EXPECT_LT(Ssim(a, noisy), 0.9);
}

// Acceptance (#3): shifting a correct texture by 1, 2 and 4 texels makes both metrics fall.
TEST(ImageMetricsTest, ShiftingATextureLowersSsimAndPsnrMonotonically) {
  std::mt19937 rng(11);
  const cv::Mat truth = synth::PaintFacade(synth::MakeFacadeLayout(16, 12, 4, true, rng), 0.02, 9);
  const cv::Rect inner(8, 8, truth.cols - 16, truth.rows - 16);
  double last_ssim = 1.0, last_psnr = std::numeric_limits<double>::infinity();  // shift 0
  EXPECT_NEAR(Ssim(truth(inner), truth(inner)), last_ssim, 1e-12);
  for (int shift : {1, 2, 4}) {
    const cv::Mat shifted = truth(inner + cv::Point(shift, 0)).clone();
    const double s = Ssim(shifted, truth(inner)), p = Psnr(shifted, truth(inner));
    EXPECT_LT(s, last_ssim) << "shift " << shift;
    EXPECT_LT(p, last_psnr) << "shift " << shift;
    last_ssim = s;
    last_psnr = p;
  }
  EXPECT_LT(last_ssim, 0.9);
}

// Acceptance (#3): SSIM agrees with scikit-image's structural_similarity (gaussian_weights=True,
// sigma=1.5, use_sample_covariance=False, data_range=255, on the same luminance) to 1e-3. The
// reference values were made by tests/fixtures/ssim/make_reference.py.
TEST(ImageMetricsTest, SsimMatchesScikitImage) {
  const fs::path dir = fs::path(TWINTEX_SOURCE_DIR) / "tests/fixtures/ssim";
  const auto ref = nlohmann::json::parse(test::ReadText(dir / "reference.json"));
  ASSERT_GE(ref["pairs"].size(), 5u);
  for (const auto& p : ref["pairs"]) {
    const cv::Mat a = cv::imread((dir / std::string(p["a"])).string(), cv::IMREAD_COLOR);
    const cv::Mat b = cv::imread((dir / std::string(p["b"])).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(a.empty() || b.empty());
    // skimage averages the map after cropping (win_size - 1) / 2 = 5 pixels on each side.
    const cv::Mat map = SsimMap(a, b);
    const double ours = cv::mean(map(cv::Rect(5, 5, map.cols - 10, map.rows - 10)))[0];
    EXPECT_NEAR(ours, p["ssim"].get<double>(), 1e-3) << p["a"];
  }
}

}  // namespace
}  // namespace twintex
