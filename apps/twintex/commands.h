// Subcommands of the twintex CLI. Each Register* adds a CLI11 subcommand whose callback runs it.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "twintex/scene/scene_loader.h"

namespace twintex::cli {

// The scene options every command shares: a positional SCENE folder, or --images/--cameras
// [--mesh]. Explicit options override what the folder provides.
struct SceneArgs {
  std::filesystem::path scene_dir, images, cameras, mesh;
  void Add(CLI::App* app, bool mesh_option = true);
  SceneInput Resolve() const;
  // Every input location (scene folder, images, calibration, meshes): outputs may not touch them.
  std::vector<std::filesystem::path> InputPaths(const SceneInput& resolved) const;
};

// View names listed one per line (first word; '#' comments), e.g. holdout.txt.
std::set<std::string> ReadViewList(const std::filesystem::path& file);

void RegisterInfo(CLI::App* app);
void RegisterConvert(CLI::App* app);
void RegisterSynth(CLI::App* app);
void RegisterEval(CLI::App* app);
void RegisterTexture(CLI::App* app);
void RegisterInpaint(CLI::App* app);
void RegisterDataset(CLI::App* app);
void RegisterConfig(CLI::App* app);
void RegisterReport(CLI::App* app);
void RegisterView(CLI::App* app);

}  // namespace twintex::cli
