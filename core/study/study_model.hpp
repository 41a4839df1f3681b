// A study: which instrument, which videos (replayable), which participant groups, and the
// options of the participant page (required items, randomised item order, free-text comment,
// consent and thank-you texts). Parsed and validated from the JSON the operator sends.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/study/instrument.hpp"

namespace startle::study {

// A video participants watch. Exactly one source: `url` (a path on this server or an http(s)
// URL), `trial` (a stored trial's rendered video, or with "source": "camera" its webcam
// recording) or `survey_video` (a survey video's id). The
// server checks at creation that a trial or survey video exists and serves video, and serves it
// to participants through their own link (server/study).
struct StudyVideo {
  std::string title;
  std::string url;
  std::string trial;
  std::string survey_video;
  bool camera = false;  // with `trial`: its webcam recording (camera.webm), not its rendering
};

// When participants rate: once after watching every video, or the items again after each video
// (answers then carry the video's index, and results can be split by video).
enum class RatingMode { once, per_video };

struct StudyOptions {
  RatingMode ratings = RatingMode::once;
  bool randomize_video_order = false;  // a fresh video order per participant, stored with them
  // Items unlock only once the video they rate (per_video) or every video (once) has been played
  // to the end, which the page reports and the store keeps as `watched`.
  bool require_watched = false;
  bool all_items_required = true;           // when false, only `required_items` are
  std::vector<std::string> required_items;  // item ids (used when all_items_required is false)
  bool randomize_item_order = false;        // a fresh order per participant, stored with them
  bool comment = true;                      // offer a free-text comment box
  std::string consent_text;
  std::string thank_you_text;
};

struct StudyDefinition {
  std::string title;
  std::string instrument;  // instrument id
  std::vector<std::string> groups;
  std::vector<StudyVideo> videos;
  StudyOptions options;

  bool item_required(const std::string& item_id) const;
};

// Throws InstrumentError (bad shape, unknown keys, required items the instrument lacks). The
// instrument is the one `instrument` names.
StudyDefinition parse_study_definition(const nlohmann::json& document, const Instrument& instrument);
// The instrument id a document names (so the caller can look it up first).
std::string study_instrument_id(const nlohmann::json& document);
nlohmann::json study_definition_to_json(const StudyDefinition& definition);
// {"title", and the one source: "url" | "trial" | "survey_video"}.
nlohmann::json study_video_to_json(const StudyVideo& video);
// The video's source as one short id for exports: "trial:<id>", "survey_video:<id>" or the URL.
std::string study_video_id(const StudyVideo& video);
// "once" | "per_video".
std::string rating_mode_name(RatingMode mode);

}  // namespace startle::study
