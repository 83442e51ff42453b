// The CLI's promises on bad input, as a new user meets them: inputs are never written to,
// nothing crashes, bad input is never a success (one line `twintex: error: FILE: problem`, exit 2,
// no output left behind).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_util.h"
#include "twintex/io/file_util.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;
using test::RunCli;
using test::WriteText;

// Every file under `dir` with its size and content hash: to show that nothing changed.
std::map<std::string, size_t> Listing(const fs::path& dir) {
  std::map<std::string, size_t> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    files[fs::relative(e.path(), dir).string()] =
        e.is_regular_file() ? std::hash<std::string>{}(test::ReadText(e.path())) : 0;
  return files;
}

size_t CountLines(const std::string& s) { return std::count(s.begin(), s.end(), '\n'); }

class HardeningTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = tmp_ / "scene";
    test::WriteSmallBoxScene(scene_, 3);
    before_ = Listing(scene_);
  }
  void TearDown() override { EXPECT_EQ(Listing(scene_), before_) << "the scene was modified"; }

  // Exit 2, one stderr line containing `problem` (after progress lines, where `after_progress`:
  // the error was found during the run).
  static void ExpectError(const test::CommandResult& r, const std::string& problem,
                          bool after_progress = false) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    const size_t last = r.err.rfind("twintex: error: ");
    EXPECT_NE(last, std::string::npos) << r.err;
    if (!after_progress) {
      EXPECT_EQ(CountLines(r.err), 1u) << r.err;
    }
    if (last == std::string::npos) return;
    const std::string line = r.err.substr(last);
    EXPECT_EQ(CountLines(line), 1u) << r.err;
    EXPECT_EQ(r.err.find("twintex: error: "), last) << r.err;
    EXPECT_NE(line.find(problem), std::string::npos) << r.err;
  }
  std::string S() const { return scene_.string(); }

  test::TempDir tmp_;
  fs::path scene_;
  std::map<std::string, size_t> before_;
};

TEST_F(HardeningTest, ConvertNeverWritesIntoItsInputs) {
  for (const char* to : {"colmap-text", "colmap-bin", "cam"})
    for (const fs::path& out :
         {scene_, scene_ / "images", scene_ / "sparse", scene_ / "new", tmp_.path()}) {
      for (const char* overwrite : {"", " --overwrite"})
        ExpectError(RunCli("convert " + S() + " --to " + std::string(to) + " --out " +
                           out.string() + overwrite),
                    "inputs are never written to");
    }
  // Through a symbolic link too.
  fs::create_directory_symlink(scene_, tmp_ / "link");
  ExpectError(RunCli("convert " + S() + " --to cam --out " + (tmp_ / "link/images").string() +
                     " --overwrite"),
              "inputs are never written to");
}

TEST_F(HardeningTest, OverwriteReplacesOnlyAnEarlierTwintexResult) {
  const fs::path user = tmp_ / "user";
  fs::create_directories(user);
  WriteText(user / "thesis.txt", "mine");
  for (const char* overwrite : {"", " --overwrite"}) {
    const auto r =
        RunCli("convert " + S() + " --to colmap-text --out " + user.string() + overwrite);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(test::ReadText(user / "thesis.txt"), "mine");
    EXPECT_EQ(std::distance(fs::directory_iterator(user), fs::directory_iterator()), 1);
  }
  // An earlier result is replaced with --overwrite, and only then.
  const fs::path out = tmp_ / "model";
  ASSERT_EQ(RunCli("convert " + S() + " --to colmap-text --out " + out.string()).exit_code, 0);
  EXPECT_TRUE(fs::exists(out / kOutputMarker));
  EXPECT_EQ(RunCli("convert " + S() + " --to colmap-text --out " + out.string()).exit_code, 2);
  EXPECT_EQ(RunCli("convert " + S() + " --to colmap-bin --out " + out.string() + " --overwrite")
                .exit_code,
            0);
  EXPECT_TRUE(fs::exists(out / "images.bin"));
  EXPECT_FALSE(fs::exists(out / "images.txt"));
}

TEST_F(HardeningTest, TextureNeverWritesIntoInputsOrAForeignFolder) {
  for (const fs::path& out : {scene_, scene_ / "images", scene_ / "textured", tmp_.path()})
    ExpectError(RunCli("texture " + S() + " --out " + out.string() + " --overwrite"),
                "inputs are never written to");
  ExpectError(RunCli("texture " + S() + " --out " + (scene_ / "proxy.ply").string()),
              "inputs are never written to");
  const fs::path user = tmp_ / "user";
  fs::create_directories(user);
  WriteText(user / "notes.txt", "mine");
  const auto before = Listing(user);
  for (const char* overwrite : {"", " --overwrite"})
    ExpectError(RunCli("texture " + S() + " --out " + user.string() + overwrite),
                "holds no twintex result");
  EXPECT_EQ(Listing(user), before);
  // --stages atlas with nothing to make it from: refused, nothing created.
  ExpectError(RunCli("texture " + S() + " --stages atlas --out " + (tmp_ / "none").string()),
              "no per-plane results");
  EXPECT_FALSE(fs::exists(tmp_ / "none"));
  // A complete result: refused without --overwrite, replaced with it, resumed with atlas.
  const fs::path out = tmp_ / "textured";
  ASSERT_EQ(RunCli("texture " + S() + " --out " + out.string()).exit_code, 0);
  EXPECT_TRUE(fs::exists(out / kOutputMarker));
  EXPECT_EQ(RunCli("texture " + S() + " --out " + out.string()).exit_code, 2);
  EXPECT_EQ(RunCli("texture " + S() + " --out " + out.string() + " --overwrite").exit_code, 0);
  EXPECT_EQ(RunCli("texture " + S() + " --stages atlas --out " + out.string()).exit_code, 0);
}

TEST_F(HardeningTest, OutputPathsTheSystemRefuses) {
  WriteText(tmp_ / "file", "x");
  for (const std::string& cmd :
       {std::string("convert ") + S() + " --to cam", std::string("texture ") + S(),
        std::string("synth --preset box")}) {
    ExpectError(RunCli(cmd + " --out ''"), "empty path");
    ExpectError(RunCli(cmd + " --out /proc/x"), "system folder");
    ExpectError(RunCli(cmd + " --out " + (tmp_ / "file/sub").string()), "is a file");
  }
  const fs::path existing = tmp_ / "dir";
  fs::create_directories(existing);
  ExpectError(RunCli("eval " + S() + " --model " + (scene_ / "proxy.ply").string() +
                     " --views 0000.jpg --out " + existing.string()),
              "");
  EXPECT_TRUE(fs::is_empty(existing));
  for (const auto& e : fs::directory_iterator(tmp_.path()))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  if (geteuid() != 0) {  // root writes anywhere
    const fs::path locked = tmp_ / "locked";
    fs::create_directories(locked);
    fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
    ExpectError(RunCli("convert " + S() + " --to cam --out " + (locked / "out").string()), "");
    fs::permissions(locked, fs::perms::owner_all);
  }
}

TEST_F(HardeningTest, ImageHeadersBeyondTheLimitAndTruncatedImages) {
  // A PNG header claiming 60000 x 60000 (the IHDR alone: nothing to decode).
  std::vector<uchar> png;
  cv::imencode(".png", cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3)), png);
  std::string giant(png.begin(), png.end());
  for (int k : {16, 20}) {
    giant[k] = 0, giant[k + 1] = 0, giant[k + 2] = char(0xEA), giant[k + 3] = 0x60;  // 60000
  }
  const std::string photo = test::ReadText(scene_ / "images/0000.jpg");
  std::string truncated = photo.substr(0, photo.size() * 2 / 3);

  // As a photo of a copy of the scene.
  for (const auto& [name, bytes] :
       std::vector<std::pair<std::string, std::string>>{{"giant", giant}, {"cut", truncated}}) {
    const fs::path copy = tmp_ / ("scene_" + name);
    test::CopyTree(scene_, copy);
    WriteText(copy / "images/0001.jpg", bytes);
    const auto r = RunCli("texture " + copy.string() + " --out " + (tmp_ / ("t_" + name)).string());
    // A truncated photo is found when it is decoded, during the run: progress lines may come
    // first on a slow machine (seen under the sanitizers).
    ExpectError(r, "0001.jpg", /*after_progress=*/name == "cut");
    EXPECT_FALSE(fs::exists(tmp_ / ("t_" + name)));
  }
  // Another format OpenCV could guess (a DICOM header: its reader crashed on this one).
  WriteText(tmp_ / "dicom.png", test::ReadText(fs::path(TWINTEX_SOURCE_DIR) /
                                               "tests/fixtures/fuzz/image/dicom_header_crash.bin"));
  ExpectError(RunCli("inpaint --image " + (tmp_ / "dicom.png").string() + " --mask " +
                     (tmp_ / "dicom.png").string() + " --out " + (tmp_ / "o.png").string()),
              "not a JPEG, PNG, TIFF or BMP image");
  // As inpaint's image and mask.
  WriteText(tmp_ / "giant.png", giant);
  WriteText(tmp_ / "cut.jpg", truncated);
  cv::imwrite((tmp_ / "mask.png").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(255)));
  ExpectError(RunCli("inpaint --image " + (tmp_ / "giant.png").string() + " --mask " +
                     (tmp_ / "mask.png").string() + " --out " + (tmp_ / "o.png").string()),
              "beyond the limit");
  ExpectError(RunCli("inpaint --image " + (scene_ / "images/0000.jpg").string() + " --mask " +
                     (tmp_ / "giant.png").string() + " --out " + (tmp_ / "o.png").string()),
              "beyond the limit");
  ExpectError(RunCli("inpaint --image " + (tmp_ / "cut.jpg").string() + " --mask " +
                     (tmp_ / "mask.png").string() + " --out " + (tmp_ / "o.png").string()),
              "truncated");
  EXPECT_FALSE(fs::exists(tmp_ / "o.png"));
  // As the texture of an OBJ given to eval.
  WriteText(tmp_ / "m.obj",
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
            "usemtl a\nf 1/1 2/2 3/3\n");
  WriteText(tmp_ / "m.mtl", "newmtl a\nmap_Kd giant.png\n");
  ExpectError(RunCli("eval " + S() + " --model " + (tmp_ / "m.obj").string() + " --views 0000.jpg"),
              "beyond the limit");
}

TEST_F(HardeningTest, ConfigFilesThatAreNotWhatTheySeem) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"views: 5\n", "views: expected a mapping"},
      {"5\n", "top level must be a mapping"},
      {std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR\xff\xfe", 18), ""},
      {"stitch:\n  enable: false\n", "stitch.enable: unknown key (did you mean stitch.enabled?)"},
      {"views:\n  occluder_treshold: 50\n", "did you mean views.occluder_threshold?"},
      {"veiws:\n  texel_size: 1\n", "veiws: unknown section (did you mean views?)"},
      {"views:\n  texel_size: [1, 2]\n", "views.texel_size: expected a single value"},
      {"views:\n  texel_size: abc\n", "views.texel_size: bad value"},
      {"views:\n  texel_size: .nan\n", "not finite"},
      {"stitch:\n  enabled: maybe\n", "expected true or false"},
  };
  for (const auto& [yaml, problem] : cases) {
    WriteText(tmp_ / "c.yaml", yaml);
    const auto r = RunCli("texture " + S() + " --config " + (tmp_ / "c.yaml").string() + " --out " +
                          (tmp_ / "o").string());
    ExpectError(r, problem);
    EXPECT_NE(r.err.find("c.yaml"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp_ / "o"));
  }
}

// A proxy moved a million units away, all cameras turned away, or every photo excluded: no
// photo texel at all is an error naming the cause, not an untextured "success".
TEST_F(HardeningTest, NoPhotoSeesTheProxy) {
  std::string ply = test::ReadText(scene_ / "proxy.ply");
  const fs::path far = tmp_ / "far.ply";
  {
    // Shift every vertex line (three numbers after end_header) by 1e6 in x.
    std::stringstream in(ply), out;
    std::string line;
    bool body = false;
    while (std::getline(in, line)) {
      std::stringstream ls(line);
      double x, y, z;
      if (body && (ls >> x >> y >> z) && std::count(line.begin(), line.end(), ' ') == 2)
        out << x + 1e6 << ' ' << y << ' ' << z << '\n';
      else
        out << line << '\n';
      if (line == "end_header") body = true;
    }
    WriteText(far, out.str());
  }
  ExpectError(RunCli("texture --images " + (scene_ / "images").string() + " --cameras " +
                     (scene_ / "sparse").string() + " --mesh " + far.string() + " --out " +
                     (tmp_ / "o").string()),
              "none of the 3 photos sees any of the", /*after_progress=*/true);
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
  WriteText(tmp_ / "all.txt", "0000.jpg\n0001.jpg\n0002.jpg\n");
  ExpectError(RunCli("texture " + S() + " --exclude-views " + (tmp_ / "all.txt").string() +
                     " --out " + (tmp_ / "o").string()),
              "every one of the 3 views is excluded", /*after_progress=*/true);
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
  // eval from a view that does not see the proxy.
  ASSERT_EQ(RunCli("texture " + S() + " --out " + (tmp_ / "t").string()).exit_code, 0);
  ExpectError(RunCli("eval --images " + (scene_ / "images").string() + " --cameras " +
                     (scene_ / "sparse").string() + " --mesh " + far.string() + " --model " +
                     (tmp_ / "t/model.glb").string() + " --views 0000.jpg"),
              "does not see the proxy");
}

TEST_F(HardeningTest, CalibrationsThatAreNotFinite) {
  const fs::path copy = tmp_ / "cams";
  test::CopyTree(scene_ / "cams", copy);
  std::string cam = test::ReadText(copy / "0000.cam");
  const size_t nl = cam.find('\n');
  const size_t sp = cam.find(' ', nl + 1);
  cam = cam.substr(0, nl + 1) + "1e308" + cam.substr(sp);
  WriteText(copy / "0000.cam", cam);
  for (const char* cmd : {"info", "convert"}) {
    const std::string extra = std::string(cmd) == "convert"
                                  ? " --to colmap-text --out " + (tmp_ / "o").string()
                                  : std::string();
    ExpectError(RunCli(std::string(cmd) + " --images " + (scene_ / "images").string() +
                       " --cameras " + copy.string() + extra),
                "not finite");
  }
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
}

TEST_F(HardeningTest, ColmapModelsWithDuplicateNamesOrDanglingTracks) {
  const fs::path sparse = tmp_ / "sparse";
  test::CopyTree(scene_ / "sparse", sparse);
  const std::string images = test::ReadText(sparse / "images.txt");
  // Rename image 2's file to image 1's.
  std::string dup = images;
  const size_t p = dup.find("0001.jpg");
  ASSERT_NE(p, std::string::npos);
  dup.replace(p, 8, "0000.jpg");
  WriteText(sparse / "images.txt", dup);
  ExpectError(
      RunCli("info --images " + (scene_ / "images").string() + " --cameras " + sparse.string()),
      "are both named '0000.jpg'");
  WriteText(sparse / "images.txt", images);
  std::string points = test::ReadText(sparse / "points3D.txt");
  // The first track element of the first point names image 999.
  size_t line = points.find('\n');
  while (points[line + 1] == '#') line = points.find('\n', line + 1);
  const size_t eol = points.find('\n', line + 1);
  std::string first = points.substr(line + 1, eol - line - 1);
  first += " 999 0";
  WriteText(sparse / "points3D.txt", points.substr(0, line + 1) + first + points.substr(eol));
  ExpectError(
      RunCli("info --images " + (scene_ / "images").string() + " --cameras " + sparse.string()),
      "image 999, which is not in the images file");
}

TEST_F(HardeningTest, InpaintLineFilesAreParsedStrictly) {
  cv::imwrite((tmp_ / "mask.png").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(255)));
  for (const char* row : {"abc def", "nan 0 10 10", "1 2 3", "1 2 3 4 5", "1 2 3 inf"}) {
    WriteText(tmp_ / "lines.txt", std::string("0 0 10 0\n") + row + "\n");
    ExpectError(RunCli("inpaint --image " + (scene_ / "images/0000.jpg").string() + " --mask " +
                       (tmp_ / "mask.png").string() + " --lines " + (tmp_ / "lines.txt").string() +
                       " --out " + (tmp_ / "o.png").string()),
                "line 2: expected four finite numbers");
  }
  EXPECT_FALSE(fs::exists(tmp_ / "o.png"));
  WriteText(tmp_ / "lines.txt", "# comment\n0 0 10 0  # trailing\n\n");
  EXPECT_EQ(RunCli("inpaint --image " + (scene_ / "images/0000.jpg").string() + " --mask " +
                   (tmp_ / "mask.png").string() + " --lines " + (tmp_ / "lines.txt").string() +
                   " --out " + (tmp_ / "o.png").string())
                .exit_code,
            0);
  ExpectError(
      RunCli("inpaint --image " + (scene_ / "images/0000.jpg").string() + " --mask " +
             (tmp_ / "mask.png").string() + " --out " + (scene_ / "images/0000.jpg").string()),
      "inputs are never written to");
}

TEST_F(HardeningTest, SynthRefusesRunawaySizes) {
  ExpectError(RunCli("synth --preset box --views 100000 --out " + (tmp_ / "o").string()), "views");
  ExpectError(
      RunCli("synth --preset building --image-size 60000x60000 --out " + (tmp_ / "o").string()),
      "image size");
  ExpectError(RunCli("synth --preset box --image-size 60000x60000 --out " + (tmp_ / "o").string()),
              "image size");
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
}

// A texel far finer than any photo resolves, on a small scene: the raster is bounded by
// views.max_plane_memory_mb, not allocated at the asked size.
TEST_F(HardeningTest, TinyTexelIsBoundedNotAllocated) {
  WriteText(tmp_ / "c.yaml",
            "views:\n  texel_size: 1e-9\n  max_plane_memory_mb: 64\nstitch:\n  enabled: false\n"
            "inpaint:\n  enabled: false\n");
  const auto r = RunCli("texture " + S() + " --config " + (tmp_ / "c.yaml").string() + " --out " +
                        (tmp_ / "o").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = nlohmann::json::parse(test::ReadText(tmp_ / "o/report.json"));
  size_t limited = 0;
  for (const auto& p : report["planes"]) {
    const double texels = p["texture_size"][0].get<double>() * p["texture_size"][1].get<double>();
    EXPECT_LE(texels * std::max(1, p["candidates"].get<int>()), 64.0 * (1 << 20) / 6) << p;
    limited += p["texel_limited_by"] != "";
  }
  EXPECT_GT(limited, 0u);
}

// A roof of 100,000 corners (an OBJ face): texture finishes and textures it. Triangulation and
// the boundary merge were quadratic in the corners (a million did not finish).
TEST_F(HardeningTest, FaceWithManyCornersIsTextured) {
  std::string obj = "# the box with a round roof\n";
  const double walls[8][3] = {{-6, -4, 0}, {6, -4, 0}, {6, 4, 0}, {-6, 4, 0},
                              {-6, -4, 9}, {6, -4, 9}, {6, 4, 9}, {-6, 4, 9}};
  for (const auto& v : walls) obj += fmt::format("v {} {} {}\n", v[0], v[1], v[2]);
  const int n = 100000;
  for (int i = 0; i < n; ++i)
    obj += fmt::format("v {:.9f} {:.9f} 9\n", 5.9 * std::cos(2 * M_PI * i / n),
                       3.9 * std::sin(2 * M_PI * i / n));
  obj += "v -30 -30 0\nv 30 -30 0\nv 30 30 0\nv -30 30 0\n";
  obj += "f 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\nf";
  for (int i = 0; i < n; ++i) obj += " " + std::to_string(9 + i);
  obj += fmt::format("\nf {} {} {} {}\n", 9 + n, 10 + n, 11 + n, 12 + n);
  WriteText(tmp_ / "round.obj", obj);
  const auto r = RunCli("texture --images " + (scene_ / "images").string() + " --cameras " +
                        (scene_ / "sparse").string() + " --mesh " + (tmp_ / "round.obj").string() +
                        " --out " + (tmp_ / "o").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = nlohmann::json::parse(test::ReadText(tmp_ / "o/report.json"));
  EXPECT_EQ(report["planes"].size(), 6u);
}

// SIGINT or SIGTERM during a run: exit 128 + signal, a note on stderr, no temporary folders.
TEST_F(HardeningTest, InterruptLeavesNoTemporaryOutput) {
  for (int sig : {SIGINT, SIGTERM}) {
    const fs::path out = tmp_ / ("int" + std::to_string(sig));
    const fs::path err = tmp_ / "err.txt";
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      freopen(err.c_str(), "w", stderr);
      freopen("/dev/null", "w", stdout);
      // synth of a larger scene: long enough to be interrupted while its staging folder exists.
      execl(TWINTEX_CLI, TWINTEX_CLI, "synth", "--preset", "building", "--image-size", "1600x1200",
            "--out", out.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    // Wait until the staging folder appears, then interrupt.
    bool staged = false;
    for (int i = 0; i < 400 && !staged; ++i) {
      usleep(25000);
      for (const auto& e : fs::directory_iterator(tmp_.path()))
        if (e.path().filename().string().find(".tmp-") != std::string::npos) staged = true;
    }
    usleep(200000);
    kill(pid, sig);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
    EXPECT_NE(test::ReadText(err).find("twintex: interrupted"), std::string::npos);
    EXPECT_TRUE(staged);
    for (const auto& e : fs::directory_iterator(tmp_.path()))
      EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
    EXPECT_FALSE(fs::exists(out));
  }
}

}  // namespace
}  // namespace twintex
