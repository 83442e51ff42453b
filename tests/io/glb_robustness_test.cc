// GLB models as eval reads them: malformed offsets, counts, indices and values are an InputError
// (the CLI's exit 2), never a crash; whatever is read is a consistent model that renders.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>

#include "test_util.h"
#include "twintex/core/error.h"
#include "twintex/io/model_io.h"
#include "twintex/render/renderer.h"
#include "twintex/synth/demo_scene.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

struct Glb {
  nlohmann::json json;
  std::string bin;
};

Glb SplitGlb(const std::string& bytes) {
  uint32_t json_length = 0, bin_length = 0;
  std::memcpy(&json_length, bytes.data() + 12, 4);
  Glb g;
  g.json = nlohmann::json::parse(bytes.substr(20, json_length));
  const size_t bin_at = 20 + json_length;
  std::memcpy(&bin_length, bytes.data() + bin_at, 4);
  g.bin = bytes.substr(bin_at + 8, bin_length);
  return g;
}

std::string PackGlb(const Glb& g) {
  std::string json = g.json.dump();
  while (json.size() % 4) json += ' ';
  std::string bin = g.bin;
  while (bin.size() % 4) bin += '\0';
  std::string out = "glTF";
  auto put = [&](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  put(2);
  put(static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  put(static_cast<uint32_t>(json.size()));
  out += "JSON";
  out += json;
  put(static_cast<uint32_t>(bin.size()));
  out.append("BIN\0", 4);
  out += bin;
  return out;
}

// A textured quad of two triangles with one 16 x 16 atlas, as WriteGlb writes it.
std::string ValidGlb(const fs::path& dir) {
  TexturedModel m;
  m.mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.mesh.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const uint32_t quad[4] = {0, 1, 2, 3};
  m.mesh.AddFace(quad, quad, -1, 0);
  m.atlases.push_back(cv::Mat(16, 16, CV_8UC3, cv::Scalar(10, 120, 230)));
  WriteGlb(dir / "valid.glb", m);
  return test::ReadText(dir / "valid.glb");
}

// What a model read from any file must satisfy for the renderer and the metrics.
void ExpectConsistent(const TexturedModel& m) {
  for (const auto& v : m.mesh.vertices) ASSERT_TRUE(v.allFinite());
  for (const auto& t : m.mesh.texcoords) ASSERT_TRUE(t.allFinite());
  for (size_t f = 0; f < m.mesh.NumFaces(); ++f) {
    for (uint32_t v : m.mesh.Face(f)) ASSERT_LT(v, m.mesh.vertices.size());
    if (m.mesh.HasTexcoords()) {
      for (uint32_t t : m.mesh.FaceTexcoords(f)) ASSERT_LT(t, m.mesh.texcoords.size());
    }
    if (!m.mesh.face_material.empty()) {
      ASSERT_LT(m.mesh.face_material[f], int(m.atlases.size()));
    }
  }
  for (const cv::Mat& a : m.atlases) ASSERT_EQ(a.type(), CV_8UC3);
}

// Walks the JSON and returns pointers to every number in it.
void Numbers(nlohmann::json* j, std::vector<nlohmann::json*>* out) {
  if (j->is_number()) out->push_back(j);
  if (j->is_structured())
    for (auto& child : *j) Numbers(&child, out);
}
void Objects(nlohmann::json* j, std::vector<nlohmann::json*>* out) {
  if (j->is_object() && !j->empty()) out->push_back(j);
  if (j->is_structured())
    for (auto& child : *j) Objects(&child, out);
}

// A fixed-seed mutator of a valid GLB: numbers in the JSON set to boundary values, keys removed,
// bytes of the binary chunk overwritten, raw bytes anywhere flipped, the file truncated.
std::string Mutate(const std::string& valid, std::mt19937* rng) {
  const int kind = std::uniform_int_distribution<int>(0, 9)(*rng);
  auto pick = [&](size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(*rng); };
  if (kind <= 4) {
    Glb g = SplitGlb(valid);
    if (kind < 4) {
      std::vector<nlohmann::json*> numbers;
      Numbers(&g.json, &numbers);
      const int64_t values[] = {0,
                                -1,
                                1,
                                3,
                                255,
                                65535,
                                2147483647,
                                2147483648,
                                4294967296,
                                1073741824,
                                int64_t(1) << 40,
                                int64_t(1) << 62};
      nlohmann::json* target = numbers[pick(numbers.size())];
      if (pick(8) == 0)
        *target = pick(2) ? 1e300 : 0.5;
      else
        *target = values[pick(std::size(values))];
    } else {
      std::vector<nlohmann::json*> objects;
      Objects(&g.json, &objects);
      nlohmann::json* o = objects[pick(objects.size())];
      auto it = o->begin();
      std::advance(it, pick(o->size()));
      o->erase(it.key());
    }
    return PackGlb(g);
  }
  std::string bytes = valid;
  if (kind < 8) {
    const Glb g = SplitGlb(valid);
    const size_t bin_at = bytes.size() - ((g.bin.size() + 3) / 4 * 4);
    const int n = 1 + int(pick(16));
    for (int i = 0; i < n; ++i) bytes[bin_at + pick(g.bin.size())] = char(pick(256));
    return bytes;
  }
  if (kind == 8) {
    for (int i = 0; i < 1 + int(pick(8)); ++i) bytes[pick(bytes.size())] ^= char(1 + pick(255));
    return bytes;
  }
  return bytes.substr(0, pick(bytes.size()));
}

class GlbRobustnessTest : public ::testing::Test {
 protected:
  void SetUp() override { valid_ = ValidGlb(tmp_.path()); }
  test::TempDir tmp_;
  std::string valid_;
};

TEST_F(GlbRobustnessTest, TheValidModelReadsBack) {
  const TexturedModel m = ReadGlbFromMemory(valid_, "valid.glb");
  ExpectConsistent(m);
  EXPECT_EQ(m.mesh.NumFaces(), 2u);
  ASSERT_EQ(m.atlases.size(), 1u);
  EXPECT_EQ(m.atlases[0].at<cv::Vec3b>(3, 3), cv::Vec3b(10, 120, 230));
}

// The cases found by hand: each was a segfault or std::bad_alloc before.
TEST_F(GlbRobustnessTest, HandMadeMalformedModels) {
  const Glb base = SplitGlb(valid_);
  const int indices = base.json["meshes"][0]["primitives"][0]["indices"].get<int>();
  const int position = base.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>();
  std::vector<std::pair<std::string, std::string>> cases;
  {
    Glb g = base;
    g.json["bufferViews"][1]["byteOffset"] = int64_t(1) << 40;
    cases.push_back({"bufferView offset 2^40", PackGlb(g)});
    g = base;
    g.json["bufferViews"][0]["byteOffset"] = int64_t(1) << 40;  // the atlas's PNG
    cases.push_back({"image bufferView offset 2^40", PackGlb(g)});
  }
  {
    Glb g = base;
    g.json["accessors"][indices]["count"] = 1073741824;  // 2^30
    cases.push_back({"index count 2^30", PackGlb(g)});
  }
  {
    Glb g = base;
    g.json["accessors"][position]["count"] = int64_t(1) << 31;
    cases.push_back({"accessor count 2^31", PackGlb(g)});
  }
  {
    Glb g = base;
    const auto& a = g.json["accessors"][indices];
    const auto& v = g.json["bufferViews"][a["bufferView"].get<int>()];
    const size_t at = v.value("byteOffset", 0) + a.value("byteOffset", 0);
    const uint32_t bad = 0x7FFFFFFF;
    ASSERT_EQ(a["componentType"].get<int>(), 5125);  // UNSIGNED_INT
    std::memcpy(g.bin.data() + at, &bad, 4);
    cases.push_back({"index 0x7FFFFFFF", PackGlb(g)});
  }
  {
    Glb g = base;
    const auto& a = g.json["accessors"][position];
    const auto& v = g.json["bufferViews"][a["bufferView"].get<int>()];
    const size_t at = v.value("byteOffset", 0) + a.value("byteOffset", 0);
    const float nan = std::nanf("");
    std::memcpy(g.bin.data() + at, &nan, 4);
    cases.push_back({"NaN vertex", PackGlb(g)});
  }
  {
    Glb g = base;
    g.json["meshes"][0]["primitives"][0]["attributes"].erase("POSITION");
    cases.push_back({"no POSITION", PackGlb(g)});
  }
  {
    Glb g = base;
    g.json["accessors"][position]["componentType"] = 5121;  // bytes where floats are expected
    cases.push_back({"POSITION of bytes", PackGlb(g)});
  }
  for (const auto& [what, bytes] : cases) {
    EXPECT_THROW(ReadGlbFromMemory(bytes, "m.glb"), InputError) << what;
    test::WriteText(tmp_ / "m.glb", bytes);
    // And through the CLI: exit 2, one line naming the file.
    DemoSceneOptions o;
    o.width = 32;
    o.height = 24;
    o.num_views = 2;
    if (!fs::exists(tmp_ / "scene")) WriteDemoScene(o, tmp_ / "scene");
    const auto r = test::RunCli("eval " + (tmp_ / "scene").string() + " --model " +
                                (tmp_ / "m.glb").string() + " --views 0000.jpg");
    EXPECT_EQ(r.exit_code, 2) << what << ": " << r.err;
    EXPECT_EQ(r.err.rfind("twintex: error: " + (tmp_ / "m.glb").string(), 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

// 300 fixed-seed mutations of a valid model (before, 19 of 300 random ones crashed eval): each is
// refused with an InputError or read as a consistent model that renders.
TEST_F(GlbRobustnessTest, MutatedModelsAreRefusedOrConsistent) {
  DemoSceneOptions small_scene;
  small_scene.width = 80;
  small_scene.height = 60;
  const Scene scene = MakeDemoScene(small_scene);
  const View& view = scene.views.front();
  const Camera camera = scene.CameraOf(view).UndistortedPinhole();
  std::mt19937 rng(20261216);
  size_t refused = 0, read = 0;
  for (int i = 0; i < 300; ++i) {
    const std::string bytes = Mutate(valid_, &rng);
    try {
      const TexturedModel m = ReadGlbFromMemory(bytes, "mutated.glb");
      ExpectConsistent(m);
      const Renderer renderer(m);
      const RenderResult r = renderer.Render(camera, view, scene.origin);
      EXPECT_FALSE(r.color.empty());
      ++read;
    } catch (const InputError&) {
      ++refused;
    }
  }
  EXPECT_EQ(refused + read, 300u);
  EXPECT_GT(refused, 100u);  // most mutations break the file
  EXPECT_GT(read, 10u);      // and some leave a valid model
}

}  // namespace
}  // namespace twintex
