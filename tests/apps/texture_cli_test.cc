// twintex texture end to end on a small synthetic building.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_util.h"
#include "twintex/eval/evaluate.h"
#include "twintex/io/mesh_io.h"
#include "twintex/io/model_io.h"
#include "twintex/pipeline/texture_config.h"
#include "twintex/scene/ray_caster.h"
#include "twintex/scene/scene_loader.h"
#include "twintex/synth/synth_scene.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

class TextureCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    test::WriteSmallBuildingScene(*dir_ / "scene");
  }
  static void TearDownTestSuite() { delete dir_; }
  static test::TempDir* dir_;
};
test::TempDir* TextureCliTest::dir_ = nullptr;

// Every model file of `a` (model.obj, .mtl, atlases, .glb) is byte-identical in `b`.
void ExpectSameModelFiles(const fs::path& a, const fs::path& b) {
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(a)) {
    const std::string name = e.path().filename().string();
    if (!name.starts_with("model")) continue;
    ++files;
    EXPECT_TRUE(test::ReadText(e.path()) == test::ReadText(b / name)) << name << " differs";
  }
  EXPECT_GE(files, 3u) << a;
}

TEST_F(TextureCliTest, TexturesTheBuildingWithinTheIssueLimits) {
  const fs::path scene = *dir_ / "scene", out = *dir_ / "out";
  const auto r =
      test::RunCli("texture " + scene.string() + " --exclude-views " +
                   (scene / "holdout.txt").string() + " --out " + out.string() + " --debug");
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
      EXPECT_EQ(holdout.find(s["view"].get<std::string>()), std::string::npos)
          << "held-out view used";
  }
  EXPECT_GE(covered / seen, 0.97);                              // #4 acceptance: coverage
  EXPECT_LE(report["mean_selected_views"].get<double>(), 6.0);  // #4 acceptance: views per plane
  EXPECT_GT(report["planes"].size(), 15u);
  // The settings the run used, every option resolved, and readable as the options again.
  // The plane memory cap is the resolved one: at most the memory budget's share.
  nlohmann::json settings = report["settings"], defaults = TextureConfigJson(TextureConfig{});
  EXPECT_LE(settings["views"]["max_plane_memory_mb"], defaults["views"]["max_plane_memory_mb"]);
  settings["views"].erase("max_plane_memory_mb");
  defaults["views"].erase("max_plane_memory_mb");
  EXPECT_EQ(settings, defaults);
  EXPECT_EQ(report["up"].size(), 3u);
  // The process asked glibc for huge pages on its heap (main.cc).
  EXPECT_TRUE(report["heap_huge_pages"].get<bool>());
  // The GLB reads back textured; eval runs on it.
  const TexturedModel m = ReadGlb(out / "model.glb");
  EXPECT_FALSE(m.atlases.empty());
  // The GLB stands upright in a y-up viewer: its root rotation takes the scene's up (+z, the
  // synthetic world's) to +y. The up is estimated from the photos: within 5 degrees.
  EXPECT_GT(m.up.z(), std::cos(5 * M_PI / 180)) << m.up.transpose();
  const auto e =
      test::RunCli("eval " + scene.string() + " --model " + (out / "model.glb").string() +
                   " --holdout " + (scene / "holdout.txt").string());
  EXPECT_EQ(e.exit_code, 0) << e.err;
}

TEST_F(TextureCliTest, SinglePlaneAndBadInputs) {
  const fs::path scene = *dir_ / "scene";
  // A malloc.hugetlb the user set is kept: here the heap's pages stay as they are.
  ASSERT_EQ(setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=0", 1), 0);
  auto r =
      test::RunCli("texture " + scene.string() + " --plane 3 --out " + (*dir_ / "one").string());
  unsetenv("GLIBC_TUNABLES");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = nlohmann::json::parse(test::ReadText(*dir_ / "one" / "report.json"));
  EXPECT_FALSE(report["heap_huge_pages"].get<bool>());
  ASSERT_EQ(report["planes"].size(), 1u);
  EXPECT_EQ(report["planes"][0]["id"], 3);
  // twintex-core run directly (not through the `twintex` launcher) sets the tunable itself and
  // executes itself again: the same heap, the same texture.
  const fs::path core = fs::path(TWINTEX_CLI).parent_path() / "twintex-core";
  ASSERT_TRUE(fs::exists(core));
  ASSERT_EQ(std::system((core.string() + " -q texture " + scene.string() + " --plane 3 --out " +
                         (*dir_ / "core").string())
                            .c_str()),
            0);
  const auto direct = nlohmann::json::parse(test::ReadText(*dir_ / "core" / "report.json"));
  EXPECT_TRUE(direct["heap_huge_pages"].get<bool>());
  EXPECT_EQ(test::ReadText(*dir_ / "core" / "model_atlas_0.png"),
            test::ReadText(*dir_ / "one" / "model_atlas_0.png"));
  r = test::RunCli("texture " + scene.string() + " --plane 999 --out " + (*dir_ / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(*dir_ / "bad"));
  test::WriteText(*dir_ / "bad.yaml", "select:\n  tau: 2\n");
  r = test::RunCli("texture " + scene.string() + " --config " + (*dir_ / "bad.yaml").string() +
                   " --out " + (*dir_ / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("select.tau"), std::string::npos) << r.err;
  for (const char* up : {"0,0,0", "1,2", "0,0,1,", "x,0,1"}) {
    r = test::RunCli("texture " + scene.string() + " --plane 3 --up " + up + " --out " +
                     (*dir_ / "bad").string());
    EXPECT_EQ(r.exit_code, 2) << up;
    EXPECT_NE(r.err.find("--up"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(*dir_ / "bad"));
  }
  r = test::RunCli("texture " + scene.string() + " --plane 3 --up 0,0,2 --out " +
                   (*dir_ / "up").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT((ReadGlb(*dir_ / "up" / "model.glb").up - Eigen::Vector3d::UnitZ()).norm(), 1e-9);
  test::WriteText(*dir_ / "ex.txt", "nope.jpg\n");
  r = test::RunCli("texture " + scene.string() + " --exclude-views " + (*dir_ / "ex.txt").string() +
                   " --out " + (*dir_ / "bad").string());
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
  r = test::RunCli("texture " + scene.string() + " --stages atlas --config " +
                   (*dir_ / "other.yaml").string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("run --stages views first"), std::string::npos) << r.err;
}

// The resume cache's key covers every input: another occluder mesh recomputes every plane.
TEST_F(TextureCliTest, AnotherOccluderMeshIsNotServedFromTheCache) {
  const fs::path scene = *dir_ / "scene", out = *dir_ / "occluders";
  test::WriteText(*dir_ / "fast.yaml", "stitch:\n  enabled: false\n");
  const std::string base = "texture " + scene.string() + " --config " +
                           (*dir_ / "fast.yaml").string() + " --out " + out.string();
  auto reused = [&] {
    return nlohmann::json::parse(test::ReadText(out / "report.json"))["planes_reused_from_work"]
        .get<size_t>();
  };
  auto r = test::RunCli(base);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string occluders = " --occluder-mesh " + (scene / "gt" / "truth.obj").string();
  r = test::RunCli(base + occluders + " --overwrite");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(reused(), 0u);
  r = test::RunCli(base + occluders + " --overwrite");  // the same command again: all reused
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(reused(), 0u);
  EXPECT_EQ(reused(), nlohmann::json::parse(test::ReadText(out / "report.json"))["planes"].size());
}

// kill -9 during the plane stage, then the same command: the planes already in OUT/work are
// reused, the model is byte-identical to an uninterrupted run's, and the killed run left no
// model that claims to be complete.
TEST_F(TextureCliTest, KilledRunResumesToTheSameModel) {
  const fs::path scene = *dir_ / "scene", whole = *dir_ / "whole", killed = *dir_ / "killed";
  auto r = test::RunCli("texture " + scene.string() + " --out " + whole.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto results = [&] {
    size_t n = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(killed / "work", ec))
      n += e.path().string().ends_with("_result.json");
    return n;
  };
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    freopen("/dev/null", "w", stderr);
    freopen("/dev/null", "w", stdout);
    execl(TWINTEX_CLI, TWINTEX_CLI, "texture", scene.c_str(), "--out", killed.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  for (int i = 0; i < 2400 && results() < 3; ++i) usleep(5000);
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed";
  const size_t done = results();
  ASSERT_GE(done, 3u);
  for (const char* f : {"model.obj", "model.glb", "report.json"})
    EXPECT_FALSE(fs::exists(killed / f)) << f;
  r = test::RunCli("texture " + scene.string() + " --out " + killed.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = nlohmann::json::parse(test::ReadText(killed / "report.json"));
  EXPECT_GE(report["planes_reused_from_work"].get<size_t>(), done);
  ExpectSameModelFiles(whole, killed);
}

// --shard 0/2 and --shard 1/2 (two processes, as on two machines sharing OUT), then --stages
// atlas: the model files are byte-identical to one process's, each shard textured about half of
// the planes, and a bad shard is refused.
TEST_F(TextureCliTest, ShardsThenAtlasGiveTheSameModel) {
  const fs::path scene = *dir_ / "scene", whole = *dir_ / "unsharded", split = *dir_ / "sharded";
  auto r = test::RunCli("texture " + scene.string() + " --out " + whole.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const size_t planes =
      nlohmann::json::parse(test::ReadText(whole / "report.json"))["planes"].size();
  size_t results = 0;
  for (const char* shard : {"0/2", "1/2"}) {
    r = test::RunCli("texture " + scene.string() + " --shard " + shard + " --out " +
                     split.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_FALSE(fs::exists(split / "model.glb"));  // a shard makes no model
    size_t now = 0;
    for (const auto& e : fs::directory_iterator(split / "work"))
      now += e.path().string().ends_with("_result.json");
    EXPECT_GE(now - results, planes / 2 - 1) << shard;
    EXPECT_LE(now - results, planes / 2 + 1) << shard;
    results = now;
  }
  EXPECT_EQ(results, planes);
  r = test::RunCli("texture " + scene.string() + " --stages atlas --out " + split.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectSameModelFiles(whole, split);
  for (const char* bad : {"2/2", "1", "a/2", "0/0"}) {
    r = test::RunCli("texture " + scene.string() + " --shard " + bad + " --out " +
                     (*dir_ / "bad_shard").string());
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.err.find("--shard"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(*dir_ / "bad_shard"));
}

// A memory budget that coarsens no plane changes nothing in the model (it decides which planes
// run side by side, and which textures wait on disk), and says what it was in report.json.
TEST_F(TextureCliTest, ASmallMemoryBudgetGivesTheSameModel) {
  const fs::path scene = *dir_ / "scene", large = *dir_ / "memory64", small = *dir_ / "memory025";
  auto r = test::RunCli("texture " + scene.string() + " --memory 64 --out " + large.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunCli("texture " + scene.string() + " --memory 0.25 --out " + small.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = nlohmann::json::parse(test::ReadText(small / "report.json"));
  EXPECT_EQ(report["memory_budget"]["total_mb"], 256);
  EXPECT_LE(report["memory_budget"]["planes_peak_admitted_mb"].get<double>(),
            report["memory_budget"]["planes_mb"].get<double>() + 1e-9);
  for (const auto& p : report["planes"]) {
    ASSERT_NE(p["texel_limited_by"], "memory") << p["id"];
    // The wait for the memory gate is reported apart from the plane's own steps.
    ASSERT_TRUE(p["seconds"].contains("memory_wait")) << p["id"];
    EXPECT_GE(p["seconds"]["memory_wait"].get<double>(), 0.0);
  }
  ExpectSameModelFiles(large, small);
  for (const char* bad : {"0.1", "-1", "nan", "x"}) {
    r = test::RunCli("texture " + scene.string() + " --memory " + bad + " --out " +
                     (*dir_ / "bad_memory").string());
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.err.find("--memory"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(*dir_ / "bad_memory"));
}

// mpirun -np 2 (ranks sharing one queue of planes and OUT): the model files are byte-identical
// to one process's, both ranks textured planes, and report.json says so.
TEST_F(TextureCliTest, MpiRanksGiveTheSameModelAsOneProcess) {
#ifndef TWINTEX_MPIEXEC
  GTEST_SKIP() << "built without MPI (install libopenmpi-dev openmpi-bin and reconfigure)";
#else
  const fs::path scene = *dir_ / "scene", whole = *dir_ / "one_process", job = *dir_ / "mpi";
  auto r = test::RunCli("texture " + scene.string() + " --out " + whole.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // As root (CI containers), Open MPI wants to be told; --oversubscribe: 2 ranks on any machine.
  const std::string command =
      std::string("OMPI_ALLOW_RUN_AS_ROOT=1 ") +
      "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 " + TWINTEX_MPIEXEC +
      " -np 2 --oversubscribe " + TWINTEX_CLI + " texture " + scene.string() + " --out " +
      job.string() + " > " + (*dir_ / "mpi.log").string() + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << test::ReadText(*dir_ / "mpi.log");
  const auto report = nlohmann::json::parse(test::ReadText(job / "report.json"));
  ASSERT_TRUE(report.contains("mpi")) << report.dump();
  EXPECT_EQ(report["mpi"]["ranks"], 2);
  double planes = 0;
  for (const auto& n : report["mpi"]["planes_per_rank"]) {
    EXPECT_GT(n.get<double>(), 0) << report["mpi"].dump();
    planes += n.get<double>();
  }
  EXPECT_EQ(planes, double(report["planes"].size()));
  ExpectSameModelFiles(whole, job);
  // Progress counts the planes handed out to both ranks: each rank's last line says all were.
  const std::string log = test::ReadText(*dir_ / "mpi.log");
  const size_t n = report["planes"].size();
  for (int rank : {0, 1})
    EXPECT_NE(log.find(fmt::format("[texture: planes handed out to 2 ranks (rank {})] {}/{} planes",
                                   rank, n, n)),
              std::string::npos)
        << log;
#endif
}

// Inpainting off and another texel size, views then atlas: the atlas stage reads the new
// entries only (a stale inpainted mask of the old size was read with them, and OpenCV threw).
TEST_F(TextureCliTest, AtlasStageAfterAnotherConfigurationReadsNoStaleEntry) {
  const fs::path scene = *dir_ / "scene", out = *dir_ / "restaged";
  test::WriteText(*dir_ / "fast.yaml", "stitch:\n  enabled: false\n");
  test::WriteText(*dir_ / "other.yaml",
                  "stitch:\n  enabled: false\ninpaint:\n  enabled: false\nviews:\n"
                  "  texel_size: 0.3\n");
  auto r = test::RunCli("texture " + scene.string() + " --config " +
                        (*dir_ / "fast.yaml").string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  bool any_inpainted = false;
  for (const auto& e : fs::directory_iterator(out / "work"))
    any_inpainted |= e.path().filename().string().find("_inpainted.png") != std::string::npos;
  ASSERT_TRUE(any_inpainted);
  const std::string other =
      " --config " + (*dir_ / "other.yaml").string() + " --out " + out.string() + " --overwrite";
  r = test::RunCli("texture " + scene.string() + " --stages views" + other);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& e : fs::directory_iterator(out / "work"))
    EXPECT_EQ(e.path().filename().string().find("_inpainted.png"), std::string::npos) << e.path();
  r = test::RunCli("texture " + scene.string() + " --stages atlas" + other);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = nlohmann::json::parse(test::ReadText(out / "report.json"));
  EXPECT_EQ(report["planes_reused_from_work"], report["planes"].size());
  for (const auto& p : report["planes"]) {
    if (p.contains("texel_size")) {
      EXPECT_NEAR(p["texel_size"].get<double>(), 0.3, 1e-9);
    }
  }
}

// OUT/debug (and so report.html) shows only pictures of the results in OUT/work: a plane
// computed again without --debug loses its old pictures, and --debug computes again a plane
// whose entry has none.
TEST_F(TextureCliTest, DebugPicturesAreThoseOfTheResultsInWork) {
  const fs::path scene = *dir_ / "scene", out = *dir_ / "pictures";
  test::WriteText(*dir_ / "a.yaml", "stitch:\n  enabled: false\n");
  test::WriteText(*dir_ / "b.yaml", "stitch:\n  enabled: false\nviews:\n  texel_size: 0.3\n");
  const std::string base = "texture " + scene.string() + " --out " + out.string() + " --overwrite";
  auto pictures = [&] {
    size_t n = 0;
    if (fs::exists(out / "debug"))
      for (const auto& e : fs::directory_iterator(out / "debug"))
        n += e.path().filename().string().ends_with("_texture.png");
    return n;
  };
  auto reused = [&] {
    return nlohmann::json::parse(test::ReadText(out / "report.json"))["planes_reused_from_work"]
        .get<size_t>();
  };
  auto r = test::RunCli(base + " --config " + (*dir_ / "a.yaml").string() + " --debug");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const size_t textured = pictures();
  ASSERT_GT(textured, 10u);
  r = test::RunCli(base + " --config " + (*dir_ / "b.yaml").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(pictures(), 0u) << "pictures of another configuration's results are left";
  r = test::RunCli(base + " --config " + (*dir_ / "b.yaml").string() + " --debug");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(pictures(), textured);
  const size_t untextured = reused();  // entries without a texture have no pictures to make
  r = test::RunCli(base + " --config " + (*dir_ / "b.yaml").string() + " --debug");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(reused(), nlohmann::json::parse(test::ReadText(out / "report.json"))["planes"].size());
  EXPECT_LT(untextured, textured);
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
  auto r =
      test::RunCli("texture " + scene.string() + " --config " + (*dir_ / "nostitch.yaml").string() +
                   " --out " + (*dir_ / "overlay").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunCli("texture " + scene.string() + " --plane 1 --debug --out " +
                   (*dir_ / "stitched").string());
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
    // Where the stitching time went, each step once, within the plane's stitching time.
    double steps = 0;
    for (const char* step : {"lines", "registration", "matching", "warp", "resampling",
                             "illumination", "seams", "blend"}) {
      ASSERT_TRUE(s["seconds"].contains(step)) << step;
      EXPECT_GE(s["seconds"][step].get<double>(), 0.0);
      steps += s["seconds"][step].get<double>();
    }
    EXPECT_LE(steps, stitched["planes"][0]["seconds"]["stitch"].get<double>());
  }
  // The two runs texture the same planes with the same selections.
  ASSERT_GT(overlay["planes"].size(), 1u);
  EXPECT_EQ(overlay["planes"][1]["selected"].size(), stitched["planes"][0]["selected"].size());
  // A bad value is refused with the file named.
  test::WriteText(*dir_ / "badstitch.yaml", "lines:\n  detector: hough\n");
  r = test::RunCli("texture " + scene.string() + " --config " +
                   (*dir_ / "badstitch.yaml").string() + " --out " + (*dir_ / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("badstitch.yaml"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(*dir_ / "bad" / "model.glb"));
}

}  // namespace
}  // namespace twintex

namespace twintex {
namespace {

// Ground photographed from the ground (every photo 1.5-2 m up): its texels are seen at 75-88
// degrees from its normal, beyond the paper's 75-degree texel limit. What a training photo
// sees there must be photo texture (views/grazing_fill), not inpainting.
TEST(GroundCaptureTest, GroundSeenAtGrazingAnglesIsPhotoTextured) {
  test::TempDir dir;
  synth::SynthOptions o = test::SmallPreset("building", 480, 360, 14);
  o.capture = "ground";
  o.holdout_fraction = 0;
  WriteSynthScene(o, dir / "scene");
  const fs::path scene = dir / "scene";
  test::WriteText(dir / "paper.yaml", "views:\n  max_grazing_angle_deg: 75\n");
  for (const char* run : {"out", "paper"}) {
    const std::string config =
        std::string(run) == "paper" ? " --config " + (dir / "paper.yaml").string() : "";
    const auto r =
        test::RunCli("texture " + scene.string() + " --out " + (dir / run).string() + config);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  // The ground texels a training photo sees unoccluded by the true geometry (gt/truth.obj, which
  // the proxy lacks: trees, cars, recesses) at up to 88 degrees, in m^2 (every other texel of the
  // gt seen mask, each counting for four); and how many of those points fall on a texel of the
  // ground's texture that is photo-textured (its observed mask in OUT/work, in the stitching
  // frame of report.json less the margin). The point count does not depend on how the coarse
  // ground texels (0.86 m) fall on the seen area's edges, as the area does.
  const auto out_report = nlohmann::json::parse(test::ReadText(dir / "out" / "report.json"));
  const nlohmann::json* ground = nullptr;
  for (const auto& p : out_report["planes"])
    if (std::abs(p["normal"][2].get<double>()) > 0.99 &&
        (!ground || p["area"].get<double>() > (*ground)["area"].get<double>()))
      ground = &p;
  ASSERT_NE(ground, nullptr);
  ASSERT_TRUE((*ground)["stitch"].contains("raster"));
  const auto& frame = (*ground)["stitch"]["raster"];
  const int margin = (*ground)["stitch"]["margin_texels"];
  auto vec3 = [](const nlohmann::json& a) {
    return Eigen::Vector3d(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
  };
  const Eigen::Vector3d corner = vec3(frame["corner"]), frame_u = vec3(frame["u"]),
                        frame_v = vec3(frame["v"]);
  const double texel = frame["texel"];
  char observed_name[64];
  std::snprintf(observed_name, sizeof observed_name, "plane_%04d_observed.png",
                (*ground)["id"].get<int>());
  const cv::Mat observed =
      cv::imread((dir / "out" / "work" / observed_name).string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(observed.empty());
  int seen_points = 0, photo_points = 0;
  const Scene s = LoadScene(ResolveSceneFolder(scene));
  const RayCaster truth(ReadMesh(scene / "gt" / "truth.obj"));
  const double cos88 = std::cos(88 * M_PI / 180);
  double seen88 = 0;
  for (const GroundTruthPlane& g : ReadGroundTruthPlanes(scene / "gt")) {
    if (g.name != "ground") continue;
    for (int r = 0; r < g.seen.rows; r += 2)
      for (int c = 0; c < g.seen.cols; c += 2) {
        if (!g.seen.at<uchar>(r, c)) continue;
        const Eigen::Vector3d X = g.raster.TexelCenter(c, r) + 0.015 * g.raster.normal;
        for (const View& v : s.views) {
          const Camera& cam = s.CameraOf(v);
          const auto px = v.Project(cam, X);
          const Eigen::Vector3d ray = v.Center() - X;
          const double d = ray.norm();
          if (!px || px->x() < 0 || px->y() < 0 || px->x() >= cam.width || px->y() >= cam.height ||
              ray.dot(g.raster.normal) < cos88 * d ||
              std::isfinite(truth.FirstHit(X.cast<float>(), (ray / d).cast<float>(), 0,
                                           static_cast<float>(d))))
            continue;
          seen88 += 4 * g.raster.texel * g.raster.texel;
          ++seen_points;
          const int col = static_cast<int>(std::floor((X - corner).dot(frame_u) / texel)) - margin,
                    row = static_cast<int>(std::floor(-(X - corner).dot(frame_v) / texel)) - margin;
          if (col >= 0 && row >= 0 && col < observed.cols && row < observed.rows &&
              observed.at<uchar>(row, col))
            ++photo_points;
          break;
        }
      }
  }
  ASSERT_GT(seen88, 100.0);
  EXPECT_GE(photo_points, 0.95 * seen_points)
      << photo_points << " of " << seen_points << " seen ground points are photo-textured";
  std::cerr << "ground: " << photo_points << " of " << seen_points
            << " points seen at up to 88 degrees are photo-textured\n";
  auto ground_photo_area = [&](const char* run) {
    const auto report = nlohmann::json::parse(test::ReadText(dir / run / "report.json"));
    double best_area = 0, photo = 0;
    for (const auto& p : report["planes"])
      if (std::abs(p["normal"][2].get<double>()) > 0.99 && p["area"].get<double>() > best_area)
        best_area = p["area"], photo = best_area * p["photo_textured_fraction"].get<double>();
    return photo;
  };
  const double textured = ground_photo_area("out"), paper = ground_photo_area("paper");
  EXPECT_GE(textured, 0.95 * seen88) << "photo-textured " << textured << " m^2 of " << seen88;
  std::cerr << "ground: photo-textured " << textured << " m^2 (75-degree limit: " << paper
            << ") of " << seen88 << " seen at up to 88 degrees\n";
  EXPECT_LT(paper, 0.5 * seen88) << "the 75-degree limit alone";
  // ... and it is the ground's texture: closer to the truth than the 75-degree run's fill.
  double psnr[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    const char* run = k == 0 ? "out" : "paper";
    const fs::path metrics = dir / (std::string(run) + ".json");
    const auto e = test::RunCli("eval " + scene.string() + " --model " +
                                (dir / run / "model.glb").string() + " --views 0000.jpg --gt " +
                                (scene / "gt").string() + " --out " + metrics.string());
    ASSERT_EQ(e.exit_code, 0) << e.err;
    const auto j = nlohmann::json::parse(test::ReadText(metrics));
    for (const auto& p : j["planes"])
      if (p["plane"] == "ground" && p["psnr"].is_number()) psnr[k] = p["psnr"];
  }
  std::cerr << "ground gt PSNR " << psnr[0] << " (75-degree limit: " << psnr[1] << ")\n";
  EXPECT_GT(psnr[0], psnr[1] + 1.0) << "ground gt PSNR, grazing fill vs the 75-degree limit";
}

}  // namespace
}  // namespace twintex
