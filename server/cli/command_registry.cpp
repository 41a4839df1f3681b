#include "server/cli/command_registry.hpp"

namespace startle::cli {

static std::vector<CommandSpec>& registry() {
  static std::vector<CommandSpec> commands;  // function-local: safe during static initialisation
  return commands;
}

void register_command(CommandSpec spec) { registry().push_back(std::move(spec)); }

const std::vector<CommandSpec>& registered_commands() { return registry(); }

void add_json_flag(CLI::App& app, bool& json) {
  app.add_flag("--json", json, "print one JSON object as the last line of output");
}

}  // namespace startle::cli
