// scenario_file: the input is a scenario file (config/scenarios/*.json, or a user scenario
// stored through PUT /api/scenarios/{name} and run later), written to a scratch file and read
// by load_scenario (core/pipeline/scenario.cpp) exactly as a run reads it: JSON parse, then
// parse_scenario, which validates it against the scenario schema with
// core/config/schema_validator.cpp (types, ranges, required keys, unknown keys, defaults,
// "format": "path" resolution) and builds the Scenario.
//
// Why: the schema validator is shared by every config file and the config update route, and a
// user scenario is operator input that reaches it verbatim. ConfigError is the documented
// refusal; any other exception, a crash or a sanitizer report is a finding, and so is a
// validated document that does not validate again unchanged (defaults filled in and paths
// resolved must be a fixpoint).
#include <cstdint>
#include <fstream>
#include <string>

#include "core/config/config_error.hpp"
#include "core/pipeline/scenario.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using startle::config::ConfigError;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  startle::fuzz::quiet_logs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto file = startle::fuzz::scratch_dir() / "scenarios" / "fuzz.json";
  static const bool made = std::filesystem::create_directories(file.parent_path());
  (void)made;
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  startle::pipeline::Scenario s;
  try {
    s = startle::pipeline::load_scenario(file);
  } catch (const ConfigError& e) {
    (void)std::string(e.what());
    return 0;
  }
  (void)s.document.dump();
  try {
    const auto again = startle::pipeline::parse_scenario(s.document, file.string(), file.parent_path());
    if (again.document != s.document)
      startle::fuzz::finding("a validated scenario changes when validated again", s.document.dump());
  } catch (const ConfigError& e) {
    startle::fuzz::finding("a validated scenario does not validate again", std::string(e.what()) + "\n" + s.document.dump());
  }
  return 0;
}
