// Helpers for tests: temporary folders, running the CLI, the shared datasets.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "twintex/core/mesh.h"
#include "twintex/synth/synth_scene.h"

namespace twintex::test {

// A preset's options at a small size, for fast tests.
synth::SynthOptions SmallPreset(const std::string& preset, int width, int height, int views);
// The minimal box scene (64x48 photos) written to `dir`.
void WriteSmallBoxScene(const std::filesystem::path& dir, int views);
// The small synthetic building of the end-to-end CLI suites (400x300 photos, 16 views, 2 of
// them held out in holdout.txt) written to `dir`.
void WriteSmallBuildingScene(const std::filesystem::path& dir);

// A fresh folder under the system temp dir, removed at destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};
// Runs the twintex CLI with `args` (a shell-quoted string).
CommandResult RunCli(const std::string& args);

// ../shared/datasets/NAME, or empty when absent (tests then GTEST_SKIP with a message).
std::filesystem::path Dataset(const std::string& name);

// A 10 x 6 wall in the plane y = 0 (normal -y) with a window hole [4,6] x [2,4], as four quads.
PolygonMesh WallWithWindow();

// A facade with a known lattice: windows every 40 px across and 56 px down, plus noise (sigma 3).
cv::Mat LatticeFacade(int width, int height);

// Writes `text` to `path`.
void WriteText(const std::filesystem::path& path, const std::string& text);
std::string ReadText(const std::filesystem::path& path);
// Recursive copy.
void CopyTree(const std::filesystem::path& from, const std::filesystem::path& to);

}  // namespace twintex::test
