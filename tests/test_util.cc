#include "test_util.h"

#include "twintex/synth/demo_scene.h"

#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <random>
#include <sstream>

namespace twintex::test {
namespace fs = std::filesystem;

TempDir::TempDir() {
  std::random_device rd;
  path_ = fs::temp_directory_path() / ("twintex_test_" + std::to_string(getpid()) + "_" +
                                       std::to_string(rd()));
  fs::create_directories(path_);
}
TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

CommandResult RunCli(const std::string& args) {
  TempDir tmp;
  const std::string cmd = std::string(TWINTEX_CLI) + " " + args + " >" + (tmp / "out").string() +
                          " 2>" + (tmp / "err").string();
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadText(tmp / "out");
  r.err = ReadText(tmp / "err");
  return r;
}

fs::path Dataset(const std::string& name) {
  const fs::path p = fs::path(TWINTEX_DATASETS) / name;
  std::error_code ec;
  return fs::is_directory(p, ec) ? fs::canonical(p) : fs::path();
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void CopyTree(const fs::path& from, const fs::path& to) {
  fs::copy(from, to, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
}

synth::SynthOptions SmallPreset(const std::string& preset, int width, int height, int views) {
  synth::SynthOptions o = synth::SynthOptions::ForPreset(preset);
  o.width = width;
  o.height = height;
  o.views = views;
  return o;
}

void WriteSmallBoxScene(const fs::path& dir, int views) {
  DemoSceneOptions o;
  o.width = 64;
  o.height = 48;
  o.num_views = views;
  WriteDemoScene(o, dir);
}

}  // namespace twintex::test
