// twintex config: the configuration file's options, from the option table.
#include <fmt/format.h>

#include "commands.h"
#include "twintex/pipeline/texture_config.h"

namespace twintex::cli {

void RegisterConfig(CLI::App* app) {
  auto* cmd = app->add_subcommand(
      "config", "Print every option of `texture --config` with its value and help (YAML)");
  struct Args {
    std::filesystem::path config;
    bool dump = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_flag("--dump", a->dump,
                "Every key with its default (or its value in --config), as a valid config file");
  cmd->add_option("--config", a->config,
                  "A configuration to print resolved (checked as texture "
                  "reads it)");
  cmd->callback([a, cmd] {
    if (!a->dump) {
      fmt::print("{}", cmd->help());
      return;
    }
    fmt::print("{}", DumpTextureConfig(ReadTextureConfig(a->config)));
  });
}

}  // namespace twintex::cli
