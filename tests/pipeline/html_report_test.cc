#include "twintex/pipeline/html_report.h"

#include <gtest/gtest.h>
#include <openssl/evp.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>

#include "test_util.h"
#include "twintex/synth/synth_scene.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

// A small textured building with --report: the page has every plane, its pictures decode and
// its links land.
TEST(HtmlReportTest, EveryPlaneWithPicturesThatDecodeAndLinksThatLand) {
  test::TempDir dir;
  synth::SynthOptions o = test::SmallPreset("building", 400, 300, 12);
  WriteSynthScene(o, dir / "scene");
  const fs::path out = dir / "out";
  const test::CommandResult r =
      test::RunCli("texture " + (dir / "scene").string() + " --report --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(out / "report.html"));
  EXPECT_FALSE(fs::exists(out / "report.html.partial"));
  const std::string html = test::ReadText(out / "report.html");
  const auto report = nlohmann::json::parse(test::ReadText(out / "report.json"));

  std::set<std::string> ids;
  const std::regex id("id=(plane-[0-9]+)"), link("href=\"#([a-z0-9-]+)\""),
      img("src=\"data:image/jpeg;base64,([A-Za-z0-9+/=]+)\"");
  for (std::sregex_iterator m(html.begin(), html.end(), id), end; m != end; ++m)
    ids.insert((*m)[1]);
  EXPECT_EQ(ids.size(), report["planes"].size());
  ids.insert("top");
  size_t links = 0;
  for (std::sregex_iterator m(html.begin(), html.end(), link), end; m != end; ++m, ++links)
    EXPECT_TRUE(ids.count((*m)[1])) << "broken link #" << (*m)[1];
  EXPECT_GE(links, 2 * report["planes"].size());
  size_t pictures = 0;
  for (std::sregex_iterator m(html.begin(), html.end(), img), end; m != end; ++m, ++pictures) {
    const std::string b64 = (*m)[1];
    std::vector<uchar> bytes(b64.size());
    const int n = EVP_DecodeBlock(bytes.data(), reinterpret_cast<const uchar*>(b64.data()),
                                  static_cast<int>(b64.size()));
    ASSERT_GT(n, 0);
    bytes.resize(n);
    const cv::Mat picture = cv::imdecode(bytes, cv::IMREAD_COLOR);
    ASSERT_FALSE(picture.empty()) << "picture " << pictures << " does not decode";
    EXPECT_LE(std::max(picture.cols, picture.rows), 640);
  }
  // At least each plane's coverage, selection, occluder and texture pictures.
  EXPECT_GE(pictures, 4 * report["planes"].size());
  EXPECT_NE(html.find("<svg class=chart"), std::string::npos);  // the timings
  EXPECT_NE(html.find("inpaint.backend"), std::string::npos);   // the settings
  EXPECT_LT(html.size(), size_t(30) << 20);

  // A folder without a report: exit 2 naming the file, nothing written.
  fs::create_directories(dir / "empty");
  const test::CommandResult bad = test::RunCli("report " + (dir / "empty").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("report.json"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "empty" / "report.html"));
}

}  // namespace
}  // namespace twintex
