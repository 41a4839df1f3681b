// scenario_file: the input is a scenario file (config/scenarios/*.json, or a user scenario
// stored through PUT /api/scenarios/{name} and run later), read as load_scenario reads it:
// JSON parse, then parse_scenario (core/pipeline/scenario.cpp), which validates it against the
// scenario schema with core/config/schema_validator.cpp (types, ranges, required keys, unknown
// keys, defaults, "format": "path" resolution) and builds the Scenario.
//
// Why: the schema validator is shared by every config file and the config update route, and a
// user scenario is operator input that reaches it verbatim. ConfigError is the documented
// refusal; any other exception, a crash or a sanitizer report is a finding, and so is a
// validated document that does not validate again (defaults filled in must be a fixpoint).
#include <cstdint>
#include <string>

#include "core/config/config_error.hpp"
#include "core/pipeline/scenario.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using nlohmann::json;
using startle::config::ConfigError;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  startle::fuzz::quiet_logs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  static const auto base = startle::fuzz::scratch_dir() / "scenarios";
  json document;
  try {
    document = json::parse(text);  // as load_scenario: a parse_error becomes a ConfigError there
  } catch (const json::parse_error&) {
    return 0;
  }
  startle::pipeline::Scenario s;
  try {
    s = startle::pipeline::parse_scenario(document, "fuzz.json", base);
  } catch (const ConfigError& e) {
    (void)std::string(e.what());
    return 0;
  }
  (void)s.document.dump();
  try {
    const auto again = startle::pipeline::parse_scenario(s.document, "fuzz.json", base);
    if (again.document != s.document) startle::fuzz::finding("a validated scenario changes when validated again", s.document.dump());
  } catch (const ConfigError& e) {
    startle::fuzz::finding("a validated scenario does not validate again", std::string(e.what()) + "\n" + s.document.dump());
  }
  return 0;
}
