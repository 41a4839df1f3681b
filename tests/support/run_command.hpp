// Runs the real startle binary (or any command) and captures exit code, stdout and stderr.
#pragma once
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include "tests/support/test_env.hpp"

namespace startle::test {

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
  // The last line of stdout parsed as JSON (the --json contract).
  nlohmann::json last_json() const {
    auto end = out.find_last_not_of("\n");
    if (end == std::string::npos) return nullptr;
    auto start = out.rfind('\n', end);
    return nlohmann::json::parse(out.substr(start == std::string::npos ? 0 : start + 1, end + 1 - (start == std::string::npos ? 0 : start + 1)));
  }
};

inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// `args` are passed to the startle binary, each quoted.
inline CommandResult run_startle(const std::vector<std::string>& args) {
  static int counter = 0;
  const auto dir = std::filesystem::temp_directory_path() / ("startle-run-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto out_file = dir / ("out" + std::to_string(counter) + ".txt");
  const auto err_file = dir / ("err" + std::to_string(counter++) + ".txt");
  std::string cmd = shell_quote(binary().string());
  for (const auto& a : args) cmd += " " + shell_quote(a);
  cmd += " >" + shell_quote(out_file.string()) + " 2>" + shell_quote(err_file.string());
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  };
  r.out = slurp(out_file);
  r.err = slurp(err_file);
  return r;
}

}  // namespace startle::test
