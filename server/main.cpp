// startle's entry point: builds the command tree from the registry and runs one command.
// Exit codes: 0 success, 1 runtime failure, 2 usage or configuration error.
#include <CLI/CLI.hpp>
#include <iostream>
#include <map>

#include "core/config/config_error.hpp"
#include "server/cli/command_registry.hpp"

int main(int argc, char** argv) {
  using namespace startle::cli;
  CLI::App app{"startle — NAO reacts to sudden, loud sounds like a startled person (fear module)", "startle"};
  app.set_version_flag("--version", STARTLE_VERSION);
  app.require_subcommand(0, 1);

  std::map<std::string, CLI::App*> groups;
  const std::map<std::string, std::string> group_help = {
      {"eval", "Evaluate a component and print its scores"},
      {"bench", "Benchmark a component (medians over repeated runs)"},
      {"train", "Train a model from data"},
      {"import", "Import data from other formats (motion capture)"},
      {"label", "Label data for training (motion clips into fear classes)"}};
  CommandRunner chosen;
  CLI::App* serve_app = nullptr;
  CommandRunner serve_runner;
  for (const auto& spec : registered_commands()) {
    CLI::App* parent = &app;
    if (!spec.group.empty()) {
      auto& g = groups[spec.group];
      if (!g) {
        auto it = group_help.find(spec.group);
        g = app.add_subcommand(spec.group, it == group_help.end() ? spec.group : it->second);
        g->require_subcommand(1);
      }
      parent = g;
    }
    CLI::App* sub = parent->add_subcommand(spec.name, spec.summary);
    CommandRunner runner = spec.setup(*sub);
    sub->callback([&chosen, runner] { chosen = runner; });
    if (spec.group.empty() && spec.name == "serve") {
      serve_app = sub;
      serve_runner = runner;
    }
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  // `startle` with no command serves, like `startle serve`.
  if (!chosen && app.get_subcommands().empty() && serve_app) chosen = serve_runner;
  if (!chosen) {
    std::cout << app.help();
    return 0;
  }
  try {
    return chosen();
  } catch (const startle::config::ConfigError& e) {
    std::cerr << "startle: " << e.what() << "\n";
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "startle: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "startle: error: " << e.what() << "\n";
    return 1;
  }
}
