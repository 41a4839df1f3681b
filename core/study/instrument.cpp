#include "core/study/instrument.hpp"

#include <sstream>
#include "core/util/json_limits.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <set>

#include "core/config/config_loader.hpp"

namespace startle::study {
namespace {

using nlohmann::json;

struct Context {
  std::string origin;
  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InstrumentError(origin + ": " + where + ": " + what);
  }
};

void check_keys(const Context& ctx, const std::string& where, const json& object, const std::set<std::string>& allowed) {
  if (!object.is_object()) ctx.fail(where, "must be an object");
  for (const auto& [key, value] : object.items())
    if (!allowed.count(key)) ctx.fail(where, "unknown key '" + key + "'");
}

std::string get_string(const Context& ctx, const std::string& where, const json& object, const std::string& key,
                       bool required) {
  if (!object.contains(key)) {
    if (required) ctx.fail(where, "missing '" + key + "'");
    return "";
  }
  if (!object[key].is_string()) ctx.fail(where + "." + key, "must be a string");
  const auto s = object[key].get<std::string>();
  if (required && s.empty()) ctx.fail(where + "." + key, "must not be empty");
  return s;
}

bool is_identifier(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return true;
}

std::map<int, std::string> parse_anchors(const Context& ctx, const std::string& where, const json& anchors,
                                         const RatingScale& scale) {
  if (!anchors.is_object()) ctx.fail(where, "must be an object mapping scale points to labels");
  std::map<int, std::string> out;
  for (const auto& [key, label] : anchors.items()) {
    std::size_t used = 0;
    int point = 0;
    try {
      point = std::stoi(key, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != key.size() || key.empty()) ctx.fail(where, "key '" + key + "' is not an integer scale point");
    if (point < scale.min || point > scale.max)
      ctx.fail(where, "anchor " + key + " is outside the scale " + std::to_string(scale.min) + ".." + std::to_string(scale.max));
    if (!label.is_string() || label.get<std::string>().empty()) ctx.fail(where + "." + key, "must be a non-empty string");
    out[point] = label.get<std::string>();
  }
  return out;
}

json anchors_json(const std::map<int, std::string>& anchors) {
  json out = json::object();
  for (const auto& [k, v] : anchors) out[std::to_string(k)] = v;
  return out;
}

}  // namespace

const InstrumentItem* Instrument::find_item(const std::string& item_id) const {
  for (const auto& item : items)
    if (item.id == item_id) return &item;
  return nullptr;
}

const std::map<int, std::string>& Instrument::anchors_for(const InstrumentItem& item) const {
  return item.anchors.empty() ? scale.anchors : item.anchors;
}

std::vector<ScaleItem> Instrument::subscale_items(const std::string& subscale_id) const {
  std::vector<ScaleItem> out;
  for (const auto& item : items)
    if (item.subscale == subscale_id)
      out.push_back({item.id, item.reverse, static_cast<double>(scale.min), static_cast<double>(scale.max)});
  return out;
}

std::vector<std::string> Instrument::item_ids() const {
  std::vector<std::string> ids;
  for (const auto& item : items) ids.push_back(item.id);
  return ids;
}

Instrument parse_instrument(const json& doc, const std::string& origin) {
  const Context ctx{origin};
  check_keys(ctx, "instrument", doc, {"id", "version", "title", "description", "source", "scale", "subscales", "items"});
  Instrument ins;
  ins.id = get_string(ctx, "instrument", doc, "id", true);
  if (!is_identifier(ins.id)) ctx.fail("instrument.id", "'" + ins.id + "' must be 1–64 letters, digits, '_', '-' or '.'");
  ins.version = get_string(ctx, "instrument", doc, "version", true);
  ins.title = get_string(ctx, "instrument", doc, "title", true);
  ins.description = get_string(ctx, "instrument", doc, "description", false);
  ins.source = get_string(ctx, "instrument", doc, "source", false);

  if (!doc.contains("scale")) ctx.fail("instrument", "missing 'scale'");
  const auto& scale = doc["scale"];
  check_keys(ctx, "scale", scale, {"min", "max", "anchors"});
  for (const char* key : {"min", "max"})
    if (!scale.contains(key) || !scale[key].is_number_integer()) ctx.fail("scale", std::string("'") + key + "' must be an integer");
  ins.scale.min = scale["min"].get<int>();
  ins.scale.max = scale["max"].get<int>();
  if (ins.scale.min >= ins.scale.max) ctx.fail("scale", "min must be below max");
  if (ins.scale.max - ins.scale.min > 100) ctx.fail("scale", "at most 101 points");
  if (scale.contains("anchors")) ins.scale.anchors = parse_anchors(ctx, "scale.anchors", scale["anchors"], ins.scale);

  std::set<std::string> subscale_ids;
  if (doc.contains("subscales")) {
    if (!doc["subscales"].is_array()) ctx.fail("subscales", "must be an array");
    for (std::size_t i = 0; i < doc["subscales"].size(); ++i) {
      const auto where = "subscales[" + std::to_string(i) + "]";
      const auto& s = doc["subscales"][i];
      check_keys(ctx, where, s, {"id", "name"});
      Subscale sub{get_string(ctx, where, s, "id", true), get_string(ctx, where, s, "name", false)};
      if (!is_identifier(sub.id)) ctx.fail(where + ".id", "'" + sub.id + "' is not a valid id");
      if (!subscale_ids.insert(sub.id).second) ctx.fail(where, "duplicate subscale id '" + sub.id + "'");
      if (sub.name.empty()) sub.name = sub.id;
      ins.subscales.push_back(sub);
    }
  }

  if (!doc.contains("items") || !doc["items"].is_array() || doc["items"].empty())
    ctx.fail("instrument", "'items' must be a non-empty array");
  if (doc["items"].size() > 1000) ctx.fail("items", "more than 1000 items");
  std::set<std::string> item_ids;
  for (std::size_t i = 0; i < doc["items"].size(); ++i) {
    const auto where = "items[" + std::to_string(i) + "]";
    const auto& it = doc["items"][i];
    check_keys(ctx, where, it, {"id", "text", "subscale", "reverse", "note", "anchors"});
    InstrumentItem item;
    item.id = get_string(ctx, where, it, "id", true);
    if (!is_identifier(item.id)) ctx.fail(where + ".id", "'" + item.id + "' is not a valid id");
    if (!item_ids.insert(item.id).second) ctx.fail(where, "duplicate item id '" + item.id + "'");
    item.text = get_string(ctx, where, it, "text", true);
    item.subscale = get_string(ctx, where, it, "subscale", false);
    if (!item.subscale.empty() && !subscale_ids.count(item.subscale))
      ctx.fail(where + ".subscale", "unknown subscale '" + item.subscale + "'");
    item.note = get_string(ctx, where, it, "note", false);
    if (it.contains("reverse")) {
      if (!it["reverse"].is_boolean()) ctx.fail(where + ".reverse", "must be true or false");
      item.reverse = it["reverse"].get<bool>();
    }
    if (it.contains("anchors")) item.anchors = parse_anchors(ctx, where + ".anchors", it["anchors"], ins.scale);
    ins.items.push_back(std::move(item));
  }
  for (const auto& sub : ins.subscales)
    if (ins.subscale_items(sub.id).empty()) ctx.fail("subscales", "subscale '" + sub.id + "' has no items");
  return ins;
}

Instrument load_instrument(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InstrumentError("cannot open instrument file " + file.string());
  std::stringstream text;
  text << in.rdbuf();
  auto parsed = util::parse_json_limited(text.str());
  if (!parsed.ok()) throw InstrumentError(file.string() + ": not valid JSON: " + parsed.error);
  return parse_instrument(parsed.value, file.string());
}

json instrument_to_json(const Instrument& ins) {
  json items = json::array();
  for (const auto& item : ins.items) {
    json j = {{"id", item.id}, {"text", item.text}};
    if (!item.subscale.empty()) j["subscale"] = item.subscale;
    if (item.reverse) j["reverse"] = true;
    if (!item.note.empty()) j["note"] = item.note;
    if (!item.anchors.empty()) j["anchors"] = anchors_json(item.anchors);
    items.push_back(j);
  }
  json subscales = json::array();
  for (const auto& s : ins.subscales) subscales.push_back({{"id", s.id}, {"name", s.name}});
  json out = {{"id", ins.id},
              {"version", ins.version},
              {"title", ins.title},
              {"scale", {{"min", ins.scale.min}, {"max", ins.scale.max}, {"anchors", anchors_json(ins.scale.anchors)}}},
              {"subscales", subscales},
              {"items", items}};
  if (!ins.description.empty()) out["description"] = ins.description;
  if (!ins.source.empty()) out["source"] = ins.source;
  return out;
}

std::map<std::string, Instrument> load_instrument_library(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw InstrumentError("instrument folder " + dir.string() + " does not exist");
  std::map<std::string, Instrument> out;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".json") continue;
    auto ins = load_instrument(entry.path());
    const auto id = ins.id;
    if (!out.emplace(id, std::move(ins)).second)
      throw InstrumentError(entry.path().string() + ": instrument id '" + id + "' is used by another file");
  }
  return out;
}

std::filesystem::path default_instrument_dir() { return config::startle_home() / "config" / "instruments"; }

void validate_answer(const Instrument& instrument, const std::string& item_id, double value) {
  const auto* item = instrument.find_item(item_id);
  if (!item) throw InstrumentError("unknown item '" + item_id + "' in instrument " + instrument.id);
  if (!std::isfinite(value) || value != std::floor(value) || value < instrument.scale.min || value > instrument.scale.max)
    throw InstrumentError("answer to " + item_id + " must be an integer from " + std::to_string(instrument.scale.min) +
                          " to " + std::to_string(instrument.scale.max));
}

}  // namespace startle::study
