// study_definition: the input is the body of POST /api/studies, taken through what that route
// does: JSON parse, study_instrument_id, lookup in the instrument library (config/instruments),
// parse_study_definition (core/study/study_model.cpp), StudyStore::create_study (SQLite, in
// memory) and reading the study back, plus a first participant link for its first group.
//
// Why: a study definition is operator input that is stored and later rendered to every
// participant; the parser must refuse any bad shape with an InstrumentError (or StudyError from
// the store) and nothing else. Any other exception, a crash or a sanitizer report is a finding;
// so is a definition that does not survive study_definition_to_json → parse, or the store.
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "core/study/instrument.hpp"
#include "core/study/study_model.hpp"
#include "core/study/study_store.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using nlohmann::json;
namespace st = startle::study;

namespace {

const std::map<std::string, st::Instrument>& instruments() {
  static const auto lib = st::load_instrument_library(std::filesystem::path(STARTLE_SOURCE_DIR) / "config" / "instruments");
  return lib;
}

std::unique_ptr<st::StudyStore> g_store;
std::size_t g_inputs = 0;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  startle::fuzz::quiet_logs();
  instruments();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (!g_store || ++g_inputs % 5000 == 0) g_store = std::make_unique<st::StudyStore>(":memory:");  // bounded growth
  const json doc = json::parse(reinterpret_cast<const char*>(data), reinterpret_cast<const char*>(data) + size, nullptr, false);
  if (doc.is_discarded()) return 0;  // the route answers 400
  st::StudyDefinition def;
  const st::Instrument* instrument = nullptr;
  try {
    const auto id = st::study_instrument_id(doc);
    const auto it = instruments().find(id);
    if (it == instruments().end()) return 0;  // the route answers 422
    instrument = &it->second;
    def = st::parse_study_definition(doc, *instrument);
  } catch (const st::InstrumentError&) {
    return 0;
  }
  const json out = st::study_definition_to_json(def);
  (void)out.dump();
  try {
    const auto again = st::parse_study_definition(out, *instrument);
    if (st::study_definition_to_json(again) != out)
      startle::fuzz::finding("study_definition_to_json → parse is not a fixpoint", out.dump());
  } catch (const st::InstrumentError& e) {
    startle::fuzz::finding("a parsed study definition does not parse again", std::string(e.what()) + "\n" + out.dump());
  }
  try {
    const auto id = g_store->create_study(def, *instrument);
    const auto stored = g_store->study(id);
    if (!stored) startle::fuzz::finding("a created study cannot be read back");
    if (st::study_definition_to_json(stored->definition) != out)
      startle::fuzz::finding("a stored study definition differs from the one created", out.dump());
    const auto p = g_store->add_participant(id, def.groups.front());
    if (!g_store->participant_by_token(p.token)) startle::fuzz::finding("a new participant's token is unknown");
  } catch (const st::StudyError&) {
    // a refusal the route maps to 4xx
  }
  return 0;
}
