// The `--config FILE` and `--set KEY.PATH=VALUE` options of every command that reads the config.
#pragma once
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace startle::cli {

inline void add_config_options(CLI::App& app, std::string& config, std::vector<std::string>& overrides) {
  app.add_option("--config", config, "config file (default: config/default.json)")->check(CLI::ExistingFile);
  app.add_option("--set", overrides, "override a config value: KEY.PATH=VALUE (repeatable)");
}

}  // namespace startle::cli
