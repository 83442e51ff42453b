#include "twintex/io/png_encode.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cstdint>
#include <opencv2/imgcodecs.hpp>
#include <string>

namespace twintex {
namespace {

// An image with smooth parts, edges and noise (what an atlas holds), `type` CV_8UC1/3/4.
cv::Mat TestImage(int rows, int cols, int type, uint64_t seed) {
  cv::Mat image(rows, cols, type);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols / 2; ++x)
      for (int c = 0; c < image.channels(); ++c)
        image.ptr<uchar>(y)[x * image.channels() + c] = static_cast<uchar>((x / 7 + y + 40 * c));
  return image;
}

int CountChunks(const std::vector<unsigned char>& png, const std::string& type) {
  int count = 0;
  for (size_t at = 8; at + 8 <= png.size();) {
    const uint32_t length = (uint32_t(png[at]) << 24) | (uint32_t(png[at + 1]) << 16) |
                            (uint32_t(png[at + 2]) << 8) | uint32_t(png[at + 3]);
    count += std::string(png.begin() + at + 4, png.begin() + at + 8) == type;
    at += 12 + length;
  }
  return count;
}

TEST(PngEncodeTest, DecodesToTheSamePixelsForEveryChannelCountAndSize) {
  // 1 row, a strip's worth, and several strips (the last one short).
  for (const cv::Size size :
       {cv::Size(1, 1), cv::Size(5, 1), cv::Size(333, 1), cv::Size(97, 61), cv::Size(1500, 700)})
    for (const int type : {CV_8UC1, CV_8UC3, CV_8UC4}) {
      const cv::Mat image = TestImage(size.height, size.width, type, size.area() + type);
      const std::vector<unsigned char> png = EncodePng(image);
      const cv::Mat decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
      ASSERT_EQ(decoded.type(), image.type()) << size << " type " << type;
      ASSERT_EQ(decoded.size(), image.size());
      EXPECT_EQ(cv::norm(decoded, image, cv::NORM_INF), 0) << size << " type " << type;
    }
}

TEST(PngEncodeTest, ALargeImageIsCutIntoStripsThatGiveOneValidStream) {
  const cv::Mat image = TestImage(1200, 2000, CV_8UC3, 7);  // 7.2 MB of rows: 7 strips
  const std::vector<unsigned char> png = EncodePng(image);
  EXPECT_GE(CountChunks(png, "IDAT"), 7);
  EXPECT_EQ(CountChunks(png, "IHDR"), 1);
  EXPECT_EQ(CountChunks(png, "IEND"), 1);
  const cv::Mat decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(decoded.size(), image.size());
  EXPECT_EQ(cv::norm(decoded, image, cv::NORM_INF), 0);
  // A wrong checksum anywhere would make libpng refuse the file: flip one bit of the last
  // strip's data and it must no longer decode to the image.
  std::vector<unsigned char> broken = png;
  broken[broken.size() - 40] ^= 0x10;
  const cv::Mat bad = cv::imdecode(broken, cv::IMREAD_UNCHANGED);
  EXPECT_TRUE(bad.empty() || cv::norm(bad, image, cv::NORM_INF) > 0);
}

TEST(PngEncodeTest, TheBytesDoNotDependOnTheNumberOfThreads) {
  const cv::Mat image = TestImage(900, 1400, CV_8UC3, 3);
  const std::vector<unsigned char> parallel = EncodePng(image);
  std::vector<unsigned char> serial;
  tbb::task_arena(1).execute([&] { serial = EncodePng(image); });
  EXPECT_EQ(parallel, serial);
}

TEST(PngEncodeTest, CompressesLikeOpenCvsDefault) {
  // The same filter and deflate settings as cv::imencode's defaults: sizes within a few percent
  // (the strips' fresh dictionaries cost a little).
  const cv::Mat image = TestImage(800, 1600, CV_8UC3, 11);
  std::vector<unsigned char> reference;
  ASSERT_TRUE(cv::imencode(".png", image, reference));
  const double ratio = double(EncodePng(image).size()) / reference.size();
  EXPECT_GT(ratio, 0.97);
  EXPECT_LT(ratio, 1.03);
}

TEST(PngEncodeTest, RefusesWhatPngCannotHoldHere) {
  EXPECT_THROW(EncodePng(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(EncodePng(cv::Mat(4, 4, CV_16UC3, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(EncodePng(cv::Mat(4, 4, CV_8UC2, cv::Scalar(0))), std::invalid_argument);
}

}  // namespace
}  // namespace twintex
