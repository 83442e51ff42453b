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
  o.holdout_fraction = 0.2;
  const fs::path scene = dir / "scene", out = dir / "out", holdout = scene / "holdout.txt";
  WriteSynthScene(o, scene);
  const test::CommandResult r = test::RunCli("texture " + scene.string() + " --exclude-views " +
                                             holdout.string() + " --report --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadText(out / "report.html").find("id=held-out"), std::string::npos);
  // With twintex eval's results in OUT/eval, the held-out views' section.
  const test::CommandResult e = test::RunCli(
      "eval " + scene.string() + " --model " + (out / "model.glb").string() + " --holdout " +
      holdout.string() + " --out " + (out / "eval" / "metrics.json").string() + " --renders " +
      (out / "eval" / "renders").string());
  ASSERT_EQ(e.exit_code, 0) << e.err;
  ASSERT_EQ(test::RunCli("report " + out.string()).exit_code, 0);
  ASSERT_TRUE(fs::exists(out / "report.html"));
  EXPECT_FALSE(fs::exists(out / "report.html.partial"));
  const std::string html = test::ReadText(out / "report.html");
  const auto report = nlohmann::json::parse(test::ReadText(out / "report.json"));

  std::set<std::string> ids;
  const std::regex id("id=([a-z0-9-]+)"), link("href=\"#([a-z0-9-]+)\"");
  for (std::sregex_iterator m(html.begin(), html.end(), id), end; m != end; ++m)
    ids.insert((*m)[1]);
  EXPECT_EQ(std::count_if(ids.begin(), ids.end(),
                          [](const std::string& i) { return i.rfind("plane-", 0) == 0; }),
            report["planes"].size());
  size_t links = 0;
  for (std::sregex_iterator m(html.begin(), html.end(), link), end; m != end; ++m, ++links)
    EXPECT_TRUE(ids.count((*m)[1])) << "broken link #" << (*m)[1];
  EXPECT_GE(links, 2 * report["planes"].size());
  size_t pictures = 0;
  // (Found by hand: std::regex recurses per character and overflows on a picture's base64.)
  const std::string prefix = "src=\"data:image/jpeg;base64,";
  for (size_t at = html.find(prefix); at != std::string::npos;
       at = html.find(prefix, at + 1), ++pictures) {
    const size_t begin = at + prefix.size(), end = html.find('"', begin);
    ASSERT_NE(end, std::string::npos);
    const std::string b64 = html.substr(begin, end - begin);
    std::vector<uchar> bytes(b64.size());
    const int n = EVP_DecodeBlock(bytes.data(), reinterpret_cast<const uchar*>(b64.data()),
                                  static_cast<int>(b64.size()));
    ASSERT_GT(n, 0);
    bytes.resize(n);
    const cv::Mat picture = cv::imdecode(bytes, cv::IMREAD_COLOR);
    ASSERT_FALSE(picture.empty()) << "picture " << pictures << " does not decode";
    EXPECT_LE(std::max(picture.cols, picture.rows), 3 * 640);
  }
  // At least each plane's coverage, selection, occluder and texture pictures.
  EXPECT_GE(pictures, 4 * report["planes"].size());
  // Seams where a plane took several photos, the inpainted texels where inpainting filled any.
  auto count = [&](const std::string& s) {
    size_t n = 0;
    for (size_t at = html.find(s); at != std::string::npos; at = html.find(s, at + 1)) ++n;
    return n;
  };
  size_t several = 0, inpainted = 0;
  for (const auto& p : report["planes"]) {
    several += p.value("selected", nlohmann::json::array()).size() >= 2;
    inpainted += p.contains("inpaint") && p["inpaint"].value("unobserved_fraction", 0.0) > 0 &&
                 !p["inpaint"].contains("synthesized_from");
  }
  ASSERT_GT(several, 0u);
  EXPECT_GE(count("alt=\"seams between photos"), several);
  EXPECT_GE(count("alt=\"inpainted (cyan)"), inpainted > 0 ? 1u : 0u);
  const auto metrics = nlohmann::json::parse(test::ReadText(out / "eval" / "metrics.json"));
  ASSERT_GE(metrics["views"].size(), 1u);
  EXPECT_NE(html.find("id=held-out"), std::string::npos);
  for (const auto& v : metrics["views"])
    EXPECT_NE(html.find("alt=\"" + v["view"].get<std::string>() + ": photo | render"),
              std::string::npos)
        << v["view"];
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
