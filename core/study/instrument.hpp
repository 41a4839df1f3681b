// Questionnaires as data: an Instrument (id + version, a rating scale with verbal anchors,
// subscales, items with text and reverse-keying) parsed and validated from JSON files such as
// config/instruments/*.json.
#pragma once
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/study/reliability.hpp"

namespace startle::study {

class InstrumentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RatingScale {
  int min = 1;
  int max = 5;
  std::map<int, std::string> anchors;  // verbal labels for some points, e.g. {1: "very low", 5: "very much"}
};

struct InstrumentItem {
  std::string id;
  std::string text;
  std::string subscale;  // "" when the item belongs to none
  bool reverse = false;  // reverse-keyed in subscale scores
  std::string note;
  std::map<int, std::string> anchors;  // the item's own anchors (semantic differentials); else the scale's
};

struct Subscale {
  std::string id;
  std::string name;
};

struct Instrument {
  std::string id;
  std::string version;
  std::string title;
  std::string description;
  std::string source;
  RatingScale scale;
  std::vector<Subscale> subscales;
  std::vector<InstrumentItem> items;

  const InstrumentItem* find_item(const std::string& item_id) const;
  // The anchors shown for an item (its own, else the scale's).
  const std::map<int, std::string>& anchors_for(const InstrumentItem& item) const;
  // The items of one subscale, as reliability.hpp wants them.
  std::vector<ScaleItem> subscale_items(const std::string& subscale_id) const;
  std::vector<std::string> item_ids() const;
};

// Validates everything (closed objects, unique ids, anchors inside the scale, known subscales);
// `origin` names the source in error messages.
Instrument parse_instrument(const nlohmann::json& document, const std::string& origin = "instrument");
Instrument load_instrument(const std::filesystem::path& file);
nlohmann::json instrument_to_json(const Instrument& instrument);

// Every *.json in `dir`, by instrument id (duplicate ids are an error).
std::map<std::string, Instrument> load_instrument_library(const std::filesystem::path& dir);
// <startle home>/config/instruments
std::filesystem::path default_instrument_dir();

// Throws InstrumentError unless `value` is an integer point of the item's scale.
void validate_answer(const Instrument& instrument, const std::string& item_id, double value);

}  // namespace startle::study
