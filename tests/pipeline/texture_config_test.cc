#include "twintex/pipeline/texture_config.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "test_util.h"
#include "twintex/core/error.h"
#include "twintex/inpaint/mmrp.h"

namespace twintex {
namespace {

TEST(TextureConfigTest, DumpReadsBackToTheSameOptions) {
  const std::string defaults = DumpTextureConfig(TextureConfig{});
  EXPECT_EQ(DumpTextureConfig(ParseTextureConfig(defaults, "dump.yaml")), defaults);
  // Every option changed, the dump keeps the changes.
  TextureConfig c;
  c.views.texel_size = 0.0123456789012345;
  c.stitch.enabled = false;
  c.select.compose = SelectOptions::Compose::kOrder;
  c.inpaint.mmrp.seed = 18446744073709551615ull;
  c.inpaint.mmrp.model = "my models/a \"b\".pt";
  c.atlas.padding = 7;
  const TextureConfig r = ParseTextureConfig(DumpTextureConfig(c), "");
  EXPECT_EQ(r.views.texel_size, c.views.texel_size);
  EXPECT_FALSE(r.stitch.enabled);
  EXPECT_EQ(r.select.compose, SelectOptions::Compose::kOrder);
  EXPECT_EQ(r.inpaint.mmrp.seed, c.inpaint.mmrp.seed);
  EXPECT_EQ(r.inpaint.mmrp.model, c.inpaint.mmrp.model);
  EXPECT_EQ(r.atlas.padding, 7);
  EXPECT_EQ(DumpTextureConfig(r), DumpTextureConfig(c));
  EXPECT_EQ(TextureConfigJson(r), TextureConfigJson(c));
}

TEST(TextureConfigTest, TableDeclaresEachKeyOnceWithHelpAndItsDefault) {
  std::set<std::string> keys;
  const nlohmann::json json = TextureConfigJson(TextureConfig{});
  size_t with_help = 0;
  for (const TextureOptionInfo& o : TextureOptionTable()) {
    EXPECT_TRUE(keys.insert(o.section + "." + o.key).second) << o.section << "." << o.key;
    EXPECT_TRUE(json.contains(o.section) && json[o.section].contains(o.key)) << o.key;
    EXPECT_FALSE(o.default_value.empty()) << o.key;
    with_help += !o.help.empty();
    for (const std::string& choice : o.choices) {          // every choice is accepted
      if (choice == "mmrp" && !MmrpAvailable()) continue;  // needs libtorch: its own test
      const std::string yaml = o.section + ":\n  " + o.key + ": " + choice + "\n";
      EXPECT_NO_THROW(ParseTextureConfig(yaml, "choice.yaml")) << yaml;
    }
  }
  EXPECT_GT(keys.size(), 90u);
  EXPECT_GE(with_help, keys.size() - 2);
  EXPECT_EQ(json["inpaint"]["backend"], "structure");
  EXPECT_EQ(json["views"]["max_texel_angle_deg"], 75.0);
}

// Each number's range, as the table declares it: its default lies inside, and a value just past
// either end is refused with the range in the message.
TEST(TextureConfigTest, ANumberOutsideItsRangeIsRefusedWithTheRange) {
  size_t ranged = 0;
  for (const TextureOptionInfo& o : TextureOptionTable()) {
    if (o.range.empty()) continue;
    ++ranged;
    double lo = -INFINITY, hi = INFINITY;
    bool lo_open = false, hi_open = false;
    char open_bracket = 0, close_bracket = 0;
    if (std::sscanf(o.range.c_str(), "in %c%lf, %lf%c", &open_bracket, &lo, &hi, &close_bracket) ==
        4) {
      lo_open = open_bracket == '(', hi_open = close_bracket == ')';
    } else if (o.range.rfind(">= ", 0) == 0) {
      lo = std::stod(o.range.substr(3));
    } else if (o.range.rfind("> ", 0) == 0) {
      lo = std::stod(o.range.substr(2)), lo_open = true;
    } else {
      ADD_FAILURE() << o.key << ": unread range " << o.range;
      continue;
    }
    const double value = std::stod(o.default_value);
    EXPECT_TRUE((lo_open ? value > lo : value >= lo) && (hi_open ? value < hi : value <= hi))
        << o.section << "." << o.key << " default " << value << " outside " << o.range;
    const bool integer = o.type == "integer";
    std::vector<double> outside;
    if (std::isfinite(lo)) outside.push_back(lo_open ? lo : lo - (integer ? 1 : 1e-3));
    if (std::isfinite(hi)) outside.push_back(hi_open ? hi : hi + (integer ? 1 : 1e-3));
    for (double v : outside) {
      const std::string yaml = fmt::format("{}:\n  {}: {}\n", o.section, o.key, v);
      try {
        ParseTextureConfig(yaml, "range.yaml");
        ADD_FAILURE() << "accepted " << yaml;
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(fmt::format("{}.{}: {} is out of range (must be {})",
                                                         o.section, o.key, v, o.range)),
                  std::string::npos)
            << e.what();
      }
    }
  }
  EXPECT_GT(ranged, 80u);
}

// A word among its choices is parsed once, into its option's enum.
TEST(TextureConfigTest, ChoicesAreParsedIntoTheirEnums) {
  const TextureConfig c = ParseTextureConfig(
      "select:\n  resolution: gradient\n  compose: order\nstitch:\n  registration: icp\n"
      "inpaint:\n  backend: telea\nlines:\n  detector: lsd\n",
      "choices.yaml");
  EXPECT_EQ(c.select.resolution, SelectOptions::Resolution::kGradient);
  EXPECT_EQ(c.select.compose, SelectOptions::Compose::kOrder);
  EXPECT_EQ(c.stitch.registration, StitchOptions::Registration::kIcp);
  EXPECT_EQ(c.inpaint.backend, InpaintBackend::kTelea);
  EXPECT_EQ(c.stitch.lines.detector, LineDetector::kLsd);
  const nlohmann::json j = TextureConfigJson(c);
  EXPECT_EQ(j["inpaint"]["backend"], "telea");
  EXPECT_EQ(j["lines"]["detector"], "lsd");
  EXPECT_EQ(j["select"]["compose"], "order");
  const TextureConfig defaults;
  EXPECT_EQ(defaults.inpaint.backend, InpaintBackend::kStructure);
  EXPECT_EQ(TextureConfigJson(defaults)["stitch"]["registration"], "edges");
}

TEST(TextureConfigTest, AWordOutsideItsChoicesIsNamed) {
  try {
    ParseTextureConfig("inpaint:\n  backend: diffusion\n", "c.yaml");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "inpaint.backend: unknown value 'diffusion' (one of: structure, mmrp, telea, "
                  "shiftmap)"),
              std::string::npos)
        << e.what();
  }
}

// The options' Check() messages name keys a user can set: every `section.key` in a message of a
// Check() in src/ whose section is the configuration's is a key of the table.
TEST(TextureConfigTest, CheckMessagesNameOnlyKeysThatExist) {
  std::set<std::string> keys, sections;
  for (const TextureOptionInfo& o : TextureOptionTable())
    keys.insert(o.section + "." + o.key), sections.insert(o.section);
  const std::regex literal("\"([^\"]*)\""), token("\\b([a-z_]+)\\.([a-z_0-9]+)(\\*?)");
  size_t checks = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(
           std::filesystem::path(TWINTEX_SOURCE_DIR) / "src")) {
    if (e.path().extension() != ".cc") continue;
    std::istringstream in(test::ReadText(e.path()));
    bool inside = false;
    for (std::string line; std::getline(in, line);) {
      if (line.find("::Check() const {") != std::string::npos) inside = true, ++checks;
      if (line == "}") inside = false;
      if (!inside) continue;
      for (std::sregex_iterator l(line.begin(), line.end(), literal), end; l != end; ++l) {
        const std::string text = (*l)[1];
        for (std::sregex_iterator t(text.begin(), text.end(), token); t != end; ++t) {
          const std::string section = (*t)[1], key = (*t)[2];
          if (!sections.count(section) || (*t)[3] == "*") continue;  // "select.lambda_*"
          EXPECT_TRUE(keys.count(section + "." + key))
              << e.path().filename().string() << ": \"" << text << "\" names " << section << "."
              << key << ", which is not a configuration key";
        }
      }
    }
  }
  EXPECT_GT(checks, 10u);
}

// docs/config.md is generated from the table (scripts/config-doc.sh): its YAML block is the dump.
TEST(ConfigDocTest, CommittedDocIsCurrent) {
  const std::string doc =
      test::ReadText(std::filesystem::path(TWINTEX_SOURCE_DIR) / "docs" / "config.md");
  const size_t begin = doc.find("```yaml\n"), end = doc.rfind("```");
  ASSERT_NE(begin, std::string::npos);
  ASSERT_GT(end, begin);
  EXPECT_EQ(doc.substr(begin + 8, end - begin - 8), DumpTextureConfig(TextureConfig{}))
      << "docs/config.md is not current: run scripts/config-doc.sh after building";
}

}  // namespace
}  // namespace twintex
