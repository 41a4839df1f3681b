// Self-registering CLI commands. Each command lives in its own file under server/commands/ and
// declares a static CommandRegistration; main() builds the CLI11 tree from the registry.
//
//   static startle::cli::CommandRegistration reg{{"eval", "doa", "Evaluate DOA on rendered clips",
//     [](CLI::App& app) {
//       auto o = std::make_shared<Options>();
//       app.add_option("--data", o->data, "dataset folder")->required();
//       startle::cli::add_json_flag(app, o->json);
//       return [o] { ...; return 0; };
//     }}};
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace startle::cli {

using CommandRunner = std::function<int()>;
using CommandSetup = std::function<CommandRunner(CLI::App& app)>;

struct CommandSpec {
  std::string group;    // "" for a top-level command (serve, detect, run-trial, analyze), else eval|bench|train
  std::string name;     // the subcommand's name within its group
  std::string summary;  // one line for --help
  CommandSetup setup;
};

void register_command(CommandSpec spec);
const std::vector<CommandSpec>& registered_commands();

struct CommandRegistration {
  explicit CommandRegistration(CommandSpec spec) { register_command(std::move(spec)); }
};

// Adds the standard --json flag: the command then prints one JSON object as its last line.
void add_json_flag(CLI::App& app, bool& json);

// A usage problem found after parsing (bad combination of options): exit code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace startle::cli
