// The participant's endpoints: the token in the path is the credential, and a participant sees
// only their own study, item and video order, and answers.
#include <algorithm>

#include "server/http/file_response.hpp"
#include "server/study/study_service.hpp"

namespace startle::server::study {
namespace {

namespace st = startle::study;
using nlohmann::json;

st::Participant require_participant(const StudyService& s, const RouteMatch& m) {
  auto p = s.store->participant_by_token(m.params.at("token"));
  if (!p) throw HttpError(http::status::not_found, "unknown participant link");
  return *p;
}

st::StoredStudy study_of(const StudyService& s, const st::Participant& p) {
  auto study = s.store->study(p.study_id);
  if (!study) throw HttpError(http::status::not_found, "unknown participant link");
  return *study;
}

std::size_t require_video_index(const RouteMatch& m, const st::StoredStudy& study) {
  const auto& text = m.params.at("index");
  const auto i = parse_video_index(text, study.definition.videos.size());
  if (!i) throw HttpError(http::status::not_found, "no video '" + text + "' in this study");
  return *i;
}

// The videos in this participant's order: `index` in the study (the one answers and the watched
// report name), `position` in their order, whether they watched it to the end, and a `url` — their
// own link for files of this server, the outside URL, or null plus `error` when the file was
// deleted since the study was made (the page says so instead of showing a dead player).
json participant_videos(const StudyService& s, const st::Participant& p, const st::StudyDefinition& d) {
  const auto watched = s.store->watched(p.id);
  const auto order = st::video_order_of(p, d.videos.size());
  json videos = json::array();
  for (std::size_t position = 0; position < order.size(); ++position) {
    const auto index = order[position];
    const auto& v = d.videos[index];
    json j = st::study_video_to_json(v);
    j["index"] = index;
    j["position"] = position;
    j["watched"] = watched.count(index) > 0;
    try {
      const auto source = resolve_video(s, v);
      j["url"] = source.external ? source.url : "/api/participant/" + p.token + "/videos/" + std::to_string(index);
    } catch (const StudyVideoError& e) {
      j["url"] = nullptr;
      j["error"] = e.what();
    }
    videos.push_back(std::move(j));
  }
  return videos;
}

json participant_view(const StudyService& s, const st::Participant& p) {
  const auto study = study_of(s, p);
  const auto& ins = study.instrument;
  json items = json::array();
  for (const auto& id : p.item_order) {
    const auto* item = ins.find_item(id);
    if (!item) continue;
    json anchors = json::object();
    for (const auto& [k, v] : ins.anchors_for(*item)) anchors[std::to_string(k)] = v;
    items.push_back({{"id", item->id}, {"text", item->text}, {"anchors", anchors}, {"required", study.definition.item_required(id)}});
  }
  // Rated once: {item: value}; per video: video_answers {"<index>": {item: value}}.
  json answers = json::object();
  json video_answers = json::object();
  for (const auto& a : s.store->current_answers(p.id)) {
    if (a.video) {
      video_answers[std::to_string(*a.video)][a.item_id] = a.value;
    } else {
      answers[a.item_id] = a.value;
    }
  }
  const auto& o = study.definition.options;
  return {{"study", {{"title", study.definition.title}}},
          {"instrument", {{"id", ins.id}, {"version", ins.version}, {"title", ins.title}}},
          {"scale", {{"min", ins.scale.min}, {"max", ins.scale.max}}},
          {"items", items},
          {"videos", participant_videos(s, p, study.definition)},
          {"options",
           {{"comment", o.comment},
            {"consent_text", o.consent_text},
            {"thank_you_text", o.thank_you_text},
            {"ratings", st::rating_mode_name(o.ratings)},
            {"require_watched", o.require_watched}}},
          {"state", {{"consented", p.consented_at.has_value()}, {"completed", p.completed_at.has_value()}}},
          {"answers", answers},
          {"video_answers", video_answers}};
}

// {"item", "value", "video"?}; `video` falls back to the batch's own.
st::AnswerInput answer_input(const json& a, const std::optional<std::size_t>& batch_video) {
  if (!a.is_object() || !a.contains("item") || !a["item"].is_string() || !a.contains("value") || !a["value"].is_number())
    throw HttpError(http::status::unprocessable_entity, "an answer is {\"item\": id, \"value\": number, \"video\": index (per-video ratings)}");
  st::AnswerInput in{a["item"].get<std::string>(), a["value"].get<double>(), batch_video};
  if (a.contains("video")) {
    if (!a["video"].is_number_unsigned() || a["video"].get<std::uint64_t>() > 1000)
      throw HttpError(http::status::unprocessable_entity, "an answer's video is the video's index in the study (0, 1, …)");
    in.video = a["video"].get<std::size_t>();
  }
  return in;
}

}  // namespace

void add_participant_routes(Router& router, const std::shared_ptr<StudyService>& service) {
  using http::verb;
  auto s = service;
  router.add(verb::get, "/api/participant/{token}", [s](const Request& req, const RouteMatch& m) {
    return json_response(req, http::status::ok, participant_view(*s, require_participant(*s, m)));
  });
  // A study video the server serves, through the participant's own link (no operator token).
  router.add(verb::get, "/api/participant/{token}/videos/{index}", [s](const Request& req, const RouteMatch& m) {
    const auto p = require_participant(*s, m);
    const auto study = study_of(*s, p);
    const auto i = require_video_index(m, study);
    StudyVideoSource source;
    try {
      source = resolve_video(*s, study.definition.videos[i]);
    } catch (const StudyVideoError& e) {
      throw HttpError(http::status::not_found, e.what(), {{"position", i}});
    }
    if (source.external) throw HttpError(http::status::not_found, "this video is served by its own URL", {{"url", source.url}});
    return file_response(req, source.file, source.mime, "private, max-age=3600");
  });
  // The page reports a video played to the end; with require_watched that unlocks its items.
  router.add(verb::post, "/api/participant/{token}/videos/{index}/watched", [s](const Request& req, const RouteMatch& m) {
    const auto p = require_participant(*s, m);
    const auto study = study_of(*s, p);
    const auto i = require_video_index(m, study);
    return guarded([&] {
      const auto at = s->store->record_watched(m.params.at("token"), i);
      return json_response(req, http::status::ok, {{"video", i}, {"watched", true}, {"watched_at", at}});
    });
  });
  router.add(verb::post, "/api/participant/{token}/consent", [s](const Request& req, const RouteMatch& m) {
    return guarded([&] {
      const auto p = s->store->record_consent(m.params.at("token"));
      return json_response(req, http::status::ok, participant_view(*s, p));
    });
  });
  router.add(verb::post, "/api/participant/{token}/answers", [s](const Request& req, const RouteMatch& m) {
    const auto body = parse_study_body(req);
    // {"item": id, "value": v, "video": i} or {"answers": [{"item", "value", "video"?}, …], "video": i}
    std::optional<std::size_t> batch_video;
    if (body.is_object() && body.contains("answers") && body.contains("video")) {
      if (!body["video"].is_number_unsigned() || body["video"].get<std::uint64_t>() > 1000)
        throw HttpError(http::status::unprocessable_entity, "video is the video's index in the study (0, 1, …)");
      batch_video = body["video"].get<std::size_t>();
    }
    std::vector<st::AnswerInput> answers;
    if (body.is_object() && body.contains("answers")) {
      if (!body["answers"].is_array() || body["answers"].size() > 1000)
        throw HttpError(http::status::unprocessable_entity, "answers must be an array of at most 1000 answers");
      for (const auto& a : body["answers"]) answers.push_back(answer_input(a, batch_video));
    } else {
      answers.push_back(answer_input(body, std::nullopt));
    }
    return guarded([&] {
      json rows = json::array();
      for (const auto& row : s->store->append_answers(m.params.at("token"), answers)) {
        json j = {{"answer_id", row.id}, {"item", row.item_id}, {"value", row.value}, {"instrument_version", row.instrument_version},
                  {"answered_at", row.answered_at}};
        if (row.video) j["video"] = *row.video;
        rows.push_back(std::move(j));
      }
      return json_response(req, http::status::created, {{"saved", rows}});
    });
  });
  router.add(verb::post, "/api/participant/{token}/comment", [s](const Request& req, const RouteMatch& m) {
    const auto body = parse_study_body(req);
    if (!body.is_object() || !body.contains("text") || !body["text"].is_string())
      throw HttpError(http::status::unprocessable_entity, "body must be {\"text\": string}");
    return guarded([&] {
      const auto row = s->store->append_comment(m.params.at("token"), body["text"].get<std::string>());
      return json_response(req, http::status::created, {{"comment_id", row.id}, {"created_at", row.created_at}});
    });
  });
  router.add(verb::post, "/api/participant/{token}/submit", [s](const Request& req, const RouteMatch& m) {
    return guarded([&] {
      const auto p = s->store->record_completion(m.params.at("token"));
      return json_response(req, http::status::ok, participant_view(*s, p));
    });
  });
}

}  // namespace startle::server::study
