// The `--config FILE` and `--set KEY.PATH=VALUE` options of every command that reads the config.
#pragma once
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "core/config/config_loader.hpp"

namespace startle::cli {

inline void add_config_options(CLI::App& app, std::string& config, std::vector<std::string>& overrides) {
  app.add_option("--config", config, "config file (default: config/default.json)")->check(CLI::ExistingFile);
  app.add_option("--set", overrides, "override a config value: KEY.PATH=VALUE (repeatable)");
}

// The config those options describe: the file (default config/default.json) with the overrides.
inline config::Config load_command_config(const std::string& config, const std::vector<std::string>& overrides) {
  return config::load_config(config.empty() ? config::default_config_path() : std::filesystem::path(config), overrides);
}

}  // namespace startle::cli
