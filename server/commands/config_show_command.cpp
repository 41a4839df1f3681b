// `startle config show [--config FILE] [--set K=V ...] [--json]`: the configuration a command
// with the same options runs with — the file, the --set overrides and every schema default,
// paths resolved — so that users see what runs instead of guessing from defaults. The operator
// token is shown as "(set)". With --json the last line is the config as one JSON object.
#include <filesystem>
#include <iostream>
#include <memory>

#include "core/config/config_loader.hpp"
#include "core/config/redacted.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"

namespace {

struct Options {
  std::string config, section;
  std::vector<std::string> overrides;
  bool json = false;
};

int run(const Options& o) {
  using namespace startle;
  const std::filesystem::path file = o.config.empty() ? config::default_config_path() : std::filesystem::path(o.config);
  const auto cfg = config::load_config(file, o.overrides);
  nlohmann::json shown = config::redacted(cfg.root);
  if (!o.section.empty()) {
    if (!shown.contains(o.section))
      throw cli::UsageError("no config section '" + o.section + "' (sections: " + [&] {
        std::string names;
        for (const auto& [k, v] : shown.items()) names += (names.empty() ? "" : ", ") + k;
        return names;
      }() + ")");
    shown = shown[o.section];
  }
  if (!o.json) std::cout << "# " << std::filesystem::absolute(file).string() << " with defaults and --set applied\n";
  cli::print_result(shown, o.json);
  return 0;
}

startle::cli::CommandRegistration registration{{"config", "show", "Print the effective configuration (file + --set + defaults)",
                                                [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("--section", o->section, "only this section, e.g. audio");
  startle::cli::add_config_options(app, o->config, o->overrides);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return run(*o); };
}}};

}  // namespace
