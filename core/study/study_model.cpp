#include "core/study/study_model.hpp"

#include <algorithm>
#include <set>

#include "core/store/store.hpp"  // trial and survey-video ids are store names

namespace startle::study {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw InstrumentError("study " + where + ": " + what);
}

void check_keys(const std::string& where, const json& object, const std::set<std::string>& allowed) {
  if (!object.is_object()) fail(where, "must be an object");
  for (const auto& [key, value] : object.items())
    if (!allowed.count(key)) fail(where, "unknown key '" + key + "'");
}

std::string text(const json& object, const std::string& key, const std::string& where, bool required,
                 std::size_t max_length = 20000) {
  if (!object.contains(key)) {
    if (required) fail(where, "missing '" + key + "'");
    return "";
  }
  if (!object[key].is_string()) fail(where + "." + key, "must be a string");
  auto s = object[key].get<std::string>();
  if (required && s.empty()) fail(where + "." + key, "must not be empty");
  if (s.size() > max_length) fail(where + "." + key, "longer than " + std::to_string(max_length) + " characters");
  return s;
}

bool flag(const json& object, const std::string& key, const std::string& where, bool fallback) {
  if (!object.contains(key)) return fallback;
  if (!object[key].is_boolean()) fail(where + "." + key, "must be true or false");
  return object[key].get<bool>();
}

bool acceptable_url(const std::string& url) {
  if (url.empty() || url.size() > 2000) return false;
  for (char c : url)
    if (static_cast<unsigned char>(c) < 0x21 || c == '"' || c == '<' || c == '>' || c == '\\') return false;
  if (url[0] == '/') return url.size() < 2 || url[1] != '/';  // same-origin path, not //host
  return url.rfind("https://", 0) == 0 || url.rfind("http://", 0) == 0;
}

}  // namespace

json study_video_to_json(const StudyVideo& v) {
  json j = {{"title", v.title}};
  if (!v.trial.empty()) {
    j["trial"] = v.trial;
    if (v.camera) j["source"] = "camera";
  } else if (!v.survey_video.empty()) {
    j["survey_video"] = v.survey_video;
  } else {
    j["url"] = v.url;
  }
  return j;
}

std::string study_video_id(const StudyVideo& v) {
  if (!v.trial.empty()) return "trial:" + v.trial + (v.camera ? "/camera" : "");
  if (!v.survey_video.empty()) return "survey_video:" + v.survey_video;
  return v.url;
}

std::string rating_mode_name(RatingMode mode) { return mode == RatingMode::per_video ? "per_video" : "once"; }

bool StudyDefinition::item_required(const std::string& item_id) const {
  if (options.all_items_required) return true;
  return std::find(options.required_items.begin(), options.required_items.end(), item_id) != options.required_items.end();
}

std::string study_instrument_id(const json& doc) {
  check_keys("definition", doc, {"title", "instrument", "groups", "videos", "options"});
  return text(doc, "instrument", "definition", true, 64);
}

StudyDefinition parse_study_definition(const json& doc, const Instrument& instrument) {
  StudyDefinition d;
  d.instrument = study_instrument_id(doc);
  if (d.instrument != instrument.id) fail("definition.instrument", "names '" + d.instrument + "', not '" + instrument.id + "'");
  d.title = text(doc, "title", "definition", true, 300);

  if (!doc.contains("groups") || !doc["groups"].is_array() || doc["groups"].empty())
    fail("definition", "'groups' must be a non-empty array of group names (e.g. [\"expert\", \"non-expert\"])");
  if (doc["groups"].size() > 20) fail("definition.groups", "at most 20 groups");
  std::set<std::string> seen;
  for (const auto& g : doc["groups"]) {
    if (!g.is_string() || g.get<std::string>().empty() || g.get<std::string>().size() > 64)
      fail("definition.groups", "each group is a non-empty string of at most 64 characters");
    for (char c : g.get<std::string>())
      if (static_cast<unsigned char>(c) < 0x20 || c == ',') fail("definition.groups", "group names cannot contain commas or control characters");
    if (!seen.insert(g.get<std::string>()).second) fail("definition.groups", "duplicate group '" + g.get<std::string>() + "'");
    d.groups.push_back(g.get<std::string>());
  }

  if (doc.contains("videos")) {
    if (!doc["videos"].is_array()) fail("definition.videos", "must be an array");
    if (doc["videos"].size() > 50) fail("definition.videos", "at most 50 videos");
    for (std::size_t i = 0; i < doc["videos"].size(); ++i) {
      const auto where = "definition.videos[" + std::to_string(i) + "]";
      const auto& v = doc["videos"][i];
      check_keys(where, v, {"title", "url", "trial", "survey_video", "source"});
      const int sources = int(v.contains("url")) + int(v.contains("trial")) + int(v.contains("survey_video"));
      if (sources != 1) fail(where, "needs exactly one of 'url', 'trial' or 'survey_video'");
      StudyVideo video{text(v, "title", where, false, 300), text(v, "url", where, false, 2000),
                       text(v, "trial", where, false, 128), text(v, "survey_video", where, false, 128), false};
      if (v.contains("url") && !acceptable_url(video.url))
        fail(where + ".url", "must be a path on this server (/…) or an http(s) URL");
      if (v.contains("trial") && !store::is_safe_name(video.trial)) fail(where + ".trial", "must be a trial id");
      if (v.contains("survey_video") && !store::is_safe_name(video.survey_video))
        fail(where + ".survey_video", "must be a survey video id");
      if (v.contains("source")) {
        const auto source = text(v, "source", where, true, 16);
        if (source != "render" && source != "camera") fail(where + ".source", "must be \"render\" or \"camera\"");
        if (!v.contains("trial")) fail(where + ".source", "only a stored trial has a source (\"trial\": \"<id>\")");
        video.camera = source == "camera";
      }
      d.videos.push_back(video);
    }
  }

  if (doc.contains("options")) {
    const auto& o = doc["options"];
    check_keys("definition.options", o,
               {"required", "randomize_item_order", "randomize_video_order", "ratings", "require_watched", "comment",
                "consent_text", "thank_you_text"});
    if (o.contains("ratings")) {
      const auto mode = o["ratings"].is_string() ? o["ratings"].get<std::string>() : "";
      if (mode == "per_video") {
        d.options.ratings = RatingMode::per_video;
      } else if (mode != "once") {
        fail("definition.options.ratings", "must be \"once\" (items once after all videos) or \"per_video\" (items after each video)");
      }
    }
    d.options.randomize_video_order = flag(o, "randomize_video_order", "definition.options", false);
    d.options.require_watched = flag(o, "require_watched", "definition.options", false);
    if (o.contains("required")) {
      const auto& r = o["required"];
      if (r.is_string() && r.get<std::string>() == "all") {
        d.options.all_items_required = true;
      } else if (r.is_array()) {
        d.options.all_items_required = false;
        for (const auto& id : r) {
          if (!id.is_string() || !instrument.find_item(id.get<std::string>()))
            fail("definition.options.required", "'" + (id.is_string() ? id.get<std::string>() : id.dump()) +
                                                    "' is not an item of " + instrument.id);
          d.options.required_items.push_back(id.get<std::string>());
        }
      } else {
        fail("definition.options.required", "must be \"all\" or an array of item ids");
      }
    }
    d.options.randomize_item_order = flag(o, "randomize_item_order", "definition.options", false);
    d.options.comment = flag(o, "comment", "definition.options", true);
    d.options.consent_text = text(o, "consent_text", "definition.options", false);
    d.options.thank_you_text = text(o, "thank_you_text", "definition.options", false);
  }
  if (d.options.ratings == RatingMode::per_video && d.videos.empty())
    fail("definition.options.ratings", "\"per_video\" needs at least one video");
  return d;
}

json study_definition_to_json(const StudyDefinition& d) {
  json videos = json::array();
  for (const auto& v : d.videos) videos.push_back(study_video_to_json(v));
  json required = d.options.all_items_required ? json("all") : json(d.options.required_items);
  return {{"title", d.title},
          {"instrument", d.instrument},
          {"groups", d.groups},
          {"videos", videos},
          {"options",
           {{"required", required},
            {"randomize_item_order", d.options.randomize_item_order},
            {"randomize_video_order", d.options.randomize_video_order},
            {"ratings", rating_mode_name(d.options.ratings)},
            {"require_watched", d.options.require_watched},
            {"comment", d.options.comment},
            {"consent_text", d.options.consent_text},
            {"thank_you_text", d.options.thank_you_text}}}};
}

}  // namespace startle::study
