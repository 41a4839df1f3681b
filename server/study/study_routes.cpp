#include "server/study/study_routes.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "core/study/csv_table.hpp"
#include "core/study/group_comparison.hpp"
#include "core/study/instrument.hpp"
#include "core/study/study_export.hpp"
#include "core/study/study_results.hpp"
#include "core/study/study_store.hpp"
#include "core/study/token.hpp"
#include "server/api/request_body.hpp"
#include "server/http/file_response.hpp"
#include "server/http/static_files.hpp"
#include "server/study/analysis_json.hpp"
#include "server/study/study_service.hpp"

namespace startle::server::study {
namespace {

namespace st = startle::study;
using nlohmann::json;
using nlohmann::ordered_json;

using Service = StudyService;

std::int64_t parse_id(const std::string& text) {
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty() || v <= 0) throw HttpError(http::status::not_found, "no study '" + text + "'");
  return v;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream parts(s);
  std::string part;
  while (std::getline(parts, part, ',')) if (!part.empty()) out.push_back(part);
  return out;
}

Response download(const Request& req, const std::string& body, const std::string& type, const std::string& filename) {
  Response res{http::status::ok, req.version()};
  res.set(http::field::content_type, type);
  res.set(http::field::cache_control, "no-store");
  res.set(http::field::content_disposition, "attachment; filename=\"" + filename + "\"");
  res.keep_alive(req.keep_alive());
  res.body() = body;
  res.prepare_payload();
  return res;
}

st::StoredStudy require_study(const Service& s, const RouteMatch& m) {
  auto study = s.store->study(parse_id(m.params.at("id")));
  if (!study) throw HttpError(http::status::not_found, "no study " + m.params.at("id"));
  return *study;
}

std::string participant_link(const st::Participant& p) { return "/study/participant.html#t=" + p.token; }

json participant_summary(const Service& s, const st::Participant& p) {
  return {{"id", p.id},
          {"group", p.group},
          {"token", p.token},
          {"link", participant_link(p)},
          {"created_at", p.created_at},
          {"consented_at", p.consented_at ? json(*p.consented_at) : json(nullptr)},
          {"completed_at", p.completed_at ? json(*p.completed_at) : json(nullptr)},
          {"answer_rows", s.store->answers_of(p.id).size()}};
}

json study_summary(const Service& s, const st::StoredStudy& study) {
  const auto participants = s.store->participants(study.id);
  std::size_t completed = 0;
  for (const auto& p : participants) completed += p.completed_at ? 1 : 0;
  return {{"id", study.id},
          {"created_at", study.created_at},
          {"definition", st::study_definition_to_json(study.definition)},
          {"instrument", {{"id", study.instrument.id}, {"version", study.instrument.version}, {"title", study.instrument.title}}},
          {"participants", participants.size()},
          {"completed", completed}};
}

// Every video of a new study must play: 422 naming the field of the first that does not.
void check_videos(const Service& s, const st::StudyDefinition& d) {
  for (std::size_t i = 0; i < d.videos.size(); ++i) {
    try {
      resolve_video(s, d.videos[i]);
    } catch (const StudyVideoError& e) {
      const std::string field = "definition.videos[" + std::to_string(i) + "]." + e.field;
      throw HttpError(http::status::unprocessable_entity, field + ": " + e.what(), {{"field", field}});
    }
  }
}

ordered_json results_json(const st::StudyResults& r) {
  ordered_json out;
  const auto& groups = r.study.definition.groups;
  out["study"] = {{"id", r.study.id}, {"title", r.study.definition.title}};
  out["instrument"] = {{"id", r.study.instrument.id}, {"version", r.study.instrument.version}, {"title", r.study.instrument.title}};
  out["scale"] = {{"min", r.study.instrument.scale.min}, {"max", r.study.instrument.scale.max}};
  out["groups"] = groups;
  // Per-video ratings: which video these results are about (null: each participant's mean over
  // the videos), and the videos to split by.
  out["ratings"] = st::rating_mode_name(r.study.definition.options.ratings);
  out["video"] = r.video ? ordered_json(*r.video) : ordered_json(nullptr);
  ordered_json videos = ordered_json::array();
  for (std::size_t i = 0; i < r.study.definition.videos.size(); ++i) {
    const auto& v = r.study.definition.videos[i];
    std::size_t watched = 0;
    for (const auto& w : r.watched) watched += w.count(i);
    videos.push_back({{"index", i}, {"title", v.title}, {"id", st::study_video_id(v)}, {"watched_by", watched}});
  }
  out["videos"] = videos;
  ordered_json counts = ordered_json::object();
  for (const auto& g : groups) {
    std::size_t n = 0;
    for (const auto& label : r.items.group_of_row) n += label == g ? 1 : 0;
    counts[g] = n;
  }
  out["participants"] = counts;
  // Per item and group: descriptives and the values themselves (for boxplots).
  ordered_json items = ordered_json::object();
  for (std::size_t i = 0; i < r.items.items.size(); ++i) {
    const auto* item = r.study.instrument.find_item(r.items.items[i]);
    ordered_json per_group = ordered_json::object();
    for (const auto& g : groups) {
      auto values = st::item_values(r.items, i, g);
      std::sort(values.begin(), values.end());
      auto d = descriptives_json(st::describe(values));
      d["values"] = values;
      per_group[g] = d;
    }
    items[r.items.items[i]] = {{"text", item ? item->text : ""}, {"groups", per_group}};
  }
  out["items"] = items;
  // The two-group tests compare the first two groups of the study, as in Table 3.
  out["comparison"] = nullptr;
  out["subscale_comparison"] = nullptr;
  if (groups.size() >= 2 && counts[groups[0]].get<std::size_t>() > 0 && counts[groups[1]].get<std::size_t>() > 0) {
    ordered_json c = comparison_json(st::compare_groups(r.items, groups[0], groups[1]));
    c["groups"] = {groups[0], groups[1]};
    out["comparison"] = c;
    if (!r.subscale_scores.items.empty()) {
      ordered_json sc = comparison_json(st::compare_groups(r.subscale_scores, groups[0], groups[1]));
      sc["groups"] = {groups[0], groups[1]};
      out["subscale_comparison"] = sc;
    }
  }
  ordered_json subscales = ordered_json::array();
  for (std::size_t k = 0; k < r.subscales.size(); ++k) {
    const auto& s = r.subscales[k];
    ordered_json per_group = ordered_json::object();
    for (const auto& g : groups) per_group[g] = descriptives_json(st::describe(st::item_values(r.subscale_scores, k, g)));
    subscales.push_back({{"id", s.id},
                         {"name", s.name},
                         {"items", s.items},
                         {"cronbach_alpha", std::isfinite(s.alpha.alpha) ? ordered_json(s.alpha.alpha) : ordered_json(nullptr)},
                         {"alpha_cases", s.alpha.n_cases},
                         {"groups", per_group}});
  }
  out["subscales"] = subscales;
  return out;
}

// `video=K` of results and exports (0-based index; absent: all videos).
std::optional<std::size_t> video_query(const RouteMatch& m, const st::StoredStudy& study) {
  const auto text = query_param(m.query, "video");
  if (text.empty()) return std::nullopt;
  try {
    return parse_video_index(text, study.definition.videos.size());
  } catch (const HttpError&) {
    throw HttpError(http::status::unprocessable_entity, "video=" + text + ": the study has " + std::to_string(study.definition.videos.size()) +
                                                            " videos (0-based index)");
  }
}

// The participant's videos in their order: index, source id, 1-based position, when watched.
ordered_json participant_video_record(const Service& s, const st::Participant& p, const st::StoredStudy& study) {
  const auto watched = s.store->watched(p.id);
  const auto order = st::video_order_of(p, study.definition.videos.size());
  ordered_json out = ordered_json::array();
  for (std::size_t position = 0; position < order.size(); ++position) {
    const auto i = order[position];
    const auto w = watched.find(i);
    out.push_back({{"index", i}, {"id", st::study_video_id(study.definition.videos[i])}, {"position", position + 1},
                   {"watched_at", w == watched.end() ? ordered_json(nullptr) : ordered_json(w->second)}});
  }
  return out;
}

Response serve_page(const Service& s, const Request& req, const std::string& name) {
  // Only plain file names from the one folder: no traversal, no hidden files.
  bool ok = !name.empty() && name.size() < 100 && name[0] != '.';
  for (char c : name) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_');
  const auto file = s.options.web_dir / name;
  std::error_code ec;
  if (!ok || !std::filesystem::is_regular_file(file, ec)) throw HttpError(http::status::not_found, "no such page");
  std::ifstream in(file, std::ios::binary);
  std::ostringstream body;
  body << in.rdbuf();
  Response res{http::status::ok, req.version()};
  res.set(http::field::content_type, mime_type_for(file));
  res.set(http::field::cache_control, "no-cache");
  // The participant page holds a credential in its URL fragment: never leak it as a referrer.
  res.set("Referrer-Policy", "no-referrer");
  res.set("X-Content-Type-Options", "nosniff");
  res.keep_alive(req.keep_alive());
  res.body() = body.str();
  res.prepare_payload();
  return res;
}

}  // namespace

StudyRoutesOptions study_routes_options(const config::Config& cfg) {
  StudyRoutesOptions o;
  const auto database = cfg.at("study.database").get<std::string>();
  o.database = database.empty() ? std::filesystem::path(cfg.at("server.data_dir").get<std::string>()) / "study.sqlite"
                                : std::filesystem::path(database);
  o.instrument_dir = cfg.at("study.instruments").get<std::string>();
  o.web_dir = cfg.at("study.web_dir").get<std::string>();
  o.max_participants_per_request = cfg.at("study.max_participants_per_request").get<std::size_t>();
  return o;
}

OperatorCheck bearer_token_check(const config::Config& cfg) {
  std::string token = cfg.at("server.operator_token").get<std::string>();
  if (token.empty())
    if (const char* env = std::getenv("STARTLE_TOKEN"); env) token = env;
  if (token.empty()) spdlog::warn("studies: no operator token (server.operator_token / STARTLE_TOKEN): study results are locked");
  return [token](const Request& req) {
    if (token.empty()) return false;
    const std::string expected = "Bearer " + token;
    const auto given = std::string(req[http::field::authorization]);
    return st::constant_time_equal(given, expected);
  };
}

void add_study_routes(Router& router, const StudyRoutesOptions& options, OperatorCheck is_operator) {
  auto s = std::make_shared<StudyService>();
  s->options = options;
  s->instruments = st::load_instrument_library(options.instrument_dir);
  s->store = std::make_unique<st::StudyStore>(options.database);
  s->is_operator = std::move(is_operator);
  spdlog::info("studies: {} instruments from {}, database {}", s->instruments.size(), options.instrument_dir.string(),
               options.database.string());
  using http::verb;

  // --- operator ---
  router.add(verb::get, "/api/instruments", [s](const Request& req, const RouteMatch&) {
    require_operator(*s, req);
    json list = json::array();
    for (const auto& [id, ins] : s->instruments)
      list.push_back({{"id", id}, {"version", ins.version}, {"title", ins.title}, {"items", ins.items.size()}, {"subscales", ins.subscales.size()}});
    return json_response(req, http::status::ok, {{"instruments", list}});
  });
  router.add(verb::get, "/api/instruments/{id}", [s](const Request& req, const RouteMatch& m) {
    require_operator(*s, req);
    auto it = s->instruments.find(m.params.at("id"));
    if (it == s->instruments.end()) throw HttpError(http::status::not_found, "no instrument '" + m.params.at("id") + "'");
    return json_response(req, http::status::ok, st::instrument_to_json(it->second));
  });
  router.add(verb::post, "/api/studies", [s](const Request& req, const RouteMatch&) {
    require_operator(*s, req);
    const auto body = parse_study_body(req);
    return guarded([&] {
      const auto instrument_id = st::study_instrument_id(body);
      auto it = s->instruments.find(instrument_id);
      if (it == s->instruments.end()) throw HttpError(http::status::unprocessable_entity, "no instrument '" + instrument_id + "'");
      const auto definition = st::parse_study_definition(body, it->second);
      check_videos(*s, definition);
      const auto id = s->store->create_study(definition, it->second);
      return json_response(req, http::status::created, study_summary(*s, *s->store->study(id)));
    });
  });
  router.add(verb::get, "/api/studies", [s](const Request& req, const RouteMatch&) {
    require_operator(*s, req);
    json list = json::array();
    for (const auto& study : s->store->studies()) list.push_back(study_summary(*s, study));
    return json_response(req, http::status::ok, {{"studies", list}});
  });
  router.add(verb::get, "/api/studies/{id}", [s](const Request& req, const RouteMatch& m) {
    require_operator(*s, req);
    return json_response(req, http::status::ok, study_summary(*s, require_study(*s, m)));
  });
  router.add(verb::post, "/api/studies/{id}/participants", [s](const Request& req, const RouteMatch& m) {
    require_operator(*s, req);
    const auto study = require_study(*s, m);
    const auto body = parse_study_body(req);
    if (!body.is_object() || !body.contains("group") || !body["group"].is_string())
      throw HttpError(http::status::unprocessable_entity, "body must be {\"group\": name, \"count\": n}");
    std::int64_t count = 1;
    if (body.contains("count")) {
      if (!body["count"].is_number_integer()) throw HttpError(http::status::unprocessable_entity, "count must be an integer");
      count = body["count"].get<std::int64_t>();
    }
    if (count < 1 || count > static_cast<std::int64_t>(s->options.max_participants_per_request))
      throw HttpError(http::status::unprocessable_entity,
                      "count must be between 1 and " + std::to_string(s->options.max_participants_per_request));
    return guarded([&] {
      json list = json::array();
      for (std::int64_t i = 0; i < count; ++i) list.push_back(participant_summary(*s, s->store->add_participant(study.id, body["group"].get<std::string>())));
      return json_response(req, http::status::created, {{"participants", list}});
    });
  });
  router.add(verb::get, "/api/studies/{id}/participants", [s](const Request& req, const RouteMatch& m) {
    require_operator(*s, req);
    const auto study = require_study(*s, m);
    json list = json::array();
    for (const auto& p : s->store->participants(study.id)) list.push_back(participant_summary(*s, p));
    return json_response(req, http::status::ok, {{"participants", list}});
  });
  router.add(verb::get, "/api/studies/{id}/results", [s](const Request& req, const RouteMatch& m) {
    require_operator(*s, req);
    const auto study = require_study(*s, m);
    const bool all = query_param(m.query, "include_incomplete") == "1";
    const auto video = video_query(m, study);
    return guarded([&] { return ordered_response(req, http::status::ok, results_json(st::study_results(*s->store, study.id, !all, video))); });
  });
  router.add(verb::get, "/api/studies/{id}/export", [s](const Request& req, const RouteMatch& m) {
    require_operator(*s, req);
    const auto study = require_study(*s, m);
    const auto format = query_param(m.query, "format");
    const auto base = "study-" + std::to_string(study.id);
    return guarded([&] {
      if (format == "long") return download(req, st::export_long_csv(*s->store, study.id), "text/csv; charset=utf-8", base + "-long.csv");
      if (format == "wide" || format.empty()) {
        const bool all = query_param(m.query, "include_incomplete") == "1";
        const auto video = video_query(m, study);
        const auto name = video ? base + "-video" + std::to_string(*video + 1) + "-wide.csv" : base + "-wide.csv";
        return download(req, st::export_wide_csv(st::study_results(*s->store, study.id, !all, video)), "text/csv; charset=utf-8", name);
      }
      if (format == "json") {
        ordered_json doc;
        doc["study"] = study_summary(*s, study);
        doc["instrument"] = st::instrument_to_json(study.instrument);
        ordered_json participants = ordered_json::array();
        for (const auto& p : s->store->participants(study.id))
          participants.push_back({{"participant", p.id}, {"group", p.group}, {"item_order", p.item_order},
                                  {"videos", participant_video_record(*s, p, study)}, {"created_at", p.created_at},
                                  {"consented_at", p.consented_at ? ordered_json(*p.consented_at) : ordered_json(nullptr)},
                                  {"completed_at", p.completed_at ? ordered_json(*p.completed_at) : ordered_json(nullptr)}});
        doc["participants"] = participants;
        ordered_json answers = ordered_json::array();
        for (const auto& a : s->store->answers(study.id))
          answers.push_back({{"answer_id", a.id}, {"participant", a.participant_id}, {"item", a.item_id}, {"value", a.value},
                             {"video", a.video ? ordered_json(*a.video) : ordered_json(nullptr)},
                             {"instrument_id", a.instrument_id}, {"instrument_version", a.instrument_version}, {"answered_at", a.answered_at}});
        doc["answers"] = answers;
        ordered_json comments = ordered_json::array();
        for (const auto& c : s->store->comments(study.id))
          comments.push_back({{"participant", c.participant_id}, {"text", c.text}, {"created_at", c.created_at}});
        doc["comments"] = comments;
        doc["results"] = results_json(st::study_results(*s->store, study.id, true));
        return download(req, doc.dump(2), "application/json", base + ".json");
      }
      throw HttpError(http::status::bad_request, "format must be long, wide or json");
    });
  });

  // CSV import: the same analysis as `startle analyze`, on an uploaded CSV body.
  router.add(verb::post, "/api/analyze", [s](const Request& req, const RouteMatch& m) {
    require_operator(*s, req);
    const auto group = query_param(m.query, "group");
    if (group.empty()) throw HttpError(http::status::bad_request, "query parameter 'group' (the group column) is required");
    try {
      const auto data = st::grouped_data_from_csv(st::parse_csv(req.body()), group, split_list(query_param(m.query, "items")));
      auto compared = split_list(query_param(m.query, "groups"));
      if (compared.empty()) compared = st::group_labels(data);
      if (compared.size() != 2)
        throw HttpError(http::status::unprocessable_entity, "the analysis compares two groups; found " + std::to_string(compared.size()) +
                                                                " (choose with groups=A,B)");
      return ordered_response(req, http::status::ok, comparison_json(st::compare_groups(data, compared[0], compared[1])));
    } catch (const st::CsvError& e) {
      throw HttpError(http::status::unprocessable_entity, std::string("malformed CSV: ") + e.what());
    } catch (const std::invalid_argument& e) {
      throw HttpError(http::status::unprocessable_entity, e.what());
    }
  });

  add_participant_routes(router, s);

  // --- pages ---
  router.add(verb::get, "/study/{file}", [s](const Request& req, const RouteMatch& m) { return serve_page(*s, req, m.params.at("file")); });
}

}  // namespace startle::server::study
