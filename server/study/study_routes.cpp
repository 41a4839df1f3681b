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

namespace startle::server::study {
namespace {

namespace st = startle::study;
using nlohmann::json;
using nlohmann::ordered_json;

struct Service {
  StudyRoutesOptions options;
  std::map<std::string, st::Instrument> instruments;
  std::unique_ptr<st::StudyStore> store;
  OperatorCheck is_operator;
};

void require_operator(const Service& s, const Request& req) {
  if (!s.is_operator || !s.is_operator(req))
    throw HttpError(http::status::unauthorized, "this endpoint needs the operator token");
}

json parse_body(const Request& req) {
  if (req.body().empty()) throw HttpError(http::status::bad_request, "a JSON body is required");
  return json_text(req.body(), "the body");
}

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

std::string percent_decode(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+') {
      out += ' ';
    } else if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
               std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

std::string query_param(const std::string& query, const std::string& key) {
  std::stringstream parts(query);
  std::string part;
  while (std::getline(parts, part, '&')) {
    const auto eq = part.find('=');
    if (percent_decode(part.substr(0, eq)) == key) return eq == std::string::npos ? "" : percent_decode(part.substr(eq + 1));
  }
  return "";
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream parts(s);
  std::string part;
  while (std::getline(parts, part, ',')) if (!part.empty()) out.push_back(part);
  return out;
}

// Maps the store's refusals onto HTTP statuses.
template <typename F>
auto guarded(F&& f) {
  try {
    return f();
  } catch (const st::StudyError& e) {
    switch (e.kind) {
      case st::StudyError::Kind::not_found: throw HttpError(http::status::not_found, e.what());
      case st::StudyError::Kind::conflict: throw HttpError(http::status::conflict, e.what());
      case st::StudyError::Kind::invalid: break;
    }
    throw HttpError(http::status::unprocessable_entity, e.what());
  } catch (const st::InstrumentError& e) {
    throw HttpError(http::status::unprocessable_entity, e.what());
  }
}

Response ordered_response(const Request& req, http::status status, const ordered_json& body) {
  Response res{status, req.version()};
  res.set(http::field::content_type, "application/json");
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  res.body() = body.dump();
  res.prepare_payload();
  return res;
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

// A study video's source; without a resolver only outside URLs can be checked (they are not).
StudyVideoSource resolve_video(const Service& s, const st::StudyVideo& v) {
  if (s.options.resolve_video) return s.options.resolve_video(v);
  if (v.trial.empty() && v.survey_video.empty() && (v.url.rfind("http://", 0) == 0 || v.url.rfind("https://", 0) == 0))
    return {true, v.url, {}, ""};
  const std::string field = !v.trial.empty() ? "trial" : !v.survey_video.empty() ? "survey_video" : "url";
  throw StudyVideoError(field, "this server serves no stored videos");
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

// What the participant page gets for each video: its own link for files this server serves.
json participant_videos(const Service& s, const st::Participant& p, const st::StudyDefinition& d) {
  json videos = json::array();
  for (std::size_t i = 0; i < d.videos.size(); ++i) {
    const auto& v = d.videos[i];
    json j = st::study_video_to_json(v);
    j["position"] = i;
    try {
      const auto source = resolve_video(s, v);
      j["url"] = source.external ? source.url : "/api/participant/" + p.token + "/videos/" + std::to_string(i);
    } catch (const StudyVideoError& e) {
      j["url"] = nullptr;  // deleted since the study was made: the page says so instead of a dead player
      j["error"] = e.what();
    }
    videos.push_back(std::move(j));
  }
  return videos;
}

// The participant's view: only their own study, items and answers.
json participant_view(const Service& s, const st::Participant& p) {
  const auto study = s.store->study(p.study_id);
  if (!study) throw HttpError(http::status::not_found, "unknown participant link");
  const auto& ins = study->instrument;
  json items = json::array();
  for (const auto& id : p.item_order) {
    const auto* item = ins.find_item(id);
    if (!item) continue;
    json anchors = json::object();
    for (const auto& [k, v] : ins.anchors_for(*item)) anchors[std::to_string(k)] = v;
    items.push_back({{"id", item->id}, {"text", item->text}, {"anchors", anchors}, {"required", study->definition.item_required(id)}});
  }
  json answers = json::object();
  for (const auto& a : s.store->current_answers(p.id)) answers[a.item_id] = a.value;
  const json videos = participant_videos(s, p, study->definition);
  const auto& o = study->definition.options;
  return {{"study", {{"title", study->definition.title}}},
          {"instrument", {{"id", ins.id}, {"version", ins.version}, {"title", ins.title}}},
          {"scale", {{"min", ins.scale.min}, {"max", ins.scale.max}}},
          {"items", items},
          {"videos", videos},
          {"options", {{"comment", o.comment}, {"consent_text", o.consent_text}, {"thank_you_text", o.thank_you_text}}},
          {"state", {{"consented", p.consented_at.has_value()}, {"completed", p.completed_at.has_value()}}},
          {"answers", answers}};
}

st::Participant require_participant(const Service& s, const RouteMatch& m) {
  auto p = s.store->participant_by_token(m.params.at("token"));
  if (!p) throw HttpError(http::status::not_found, "unknown participant link");
  return *p;
}

ordered_json results_json(const st::StudyResults& r) {
  ordered_json out;
  const auto& groups = r.study.definition.groups;
  out["study"] = {{"id", r.study.id}, {"title", r.study.definition.title}};
  out["instrument"] = {{"id", r.study.instrument.id}, {"version", r.study.instrument.version}, {"title", r.study.instrument.title}};
  out["scale"] = {{"min", r.study.instrument.scale.min}, {"max", r.study.instrument.scale.max}};
  out["groups"] = groups;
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
  auto s = std::make_shared<Service>();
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
    const auto body = parse_body(req);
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
    const auto body = parse_body(req);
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
    return guarded([&] { return ordered_response(req, http::status::ok, results_json(st::study_results(*s->store, study.id, !all))); });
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
        return download(req, st::export_wide_csv(st::study_results(*s->store, study.id, !all)), "text/csv; charset=utf-8", base + "-wide.csv");
      }
      if (format == "json") {
        ordered_json doc;
        doc["study"] = study_summary(*s, study);
        doc["instrument"] = st::instrument_to_json(study.instrument);
        ordered_json participants = ordered_json::array();
        for (const auto& p : s->store->participants(study.id))
          participants.push_back({{"participant", p.id}, {"group", p.group}, {"item_order", p.item_order}, {"created_at", p.created_at},
                                  {"consented_at", p.consented_at ? ordered_json(*p.consented_at) : ordered_json(nullptr)},
                                  {"completed_at", p.completed_at ? ordered_json(*p.completed_at) : ordered_json(nullptr)}});
        doc["participants"] = participants;
        ordered_json answers = ordered_json::array();
        for (const auto& a : s->store->answers(study.id))
          answers.push_back({{"answer_id", a.id}, {"participant", a.participant_id}, {"item", a.item_id}, {"value", a.value},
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

  // --- participant (the token is the credential) ---
  router.add(verb::get, "/api/participant/{token}", [s](const Request& req, const RouteMatch& m) {
    return json_response(req, http::status::ok, participant_view(*s, require_participant(*s, m)));
  });
  // A study video the server serves, through the participant's own link (no operator token).
  router.add(verb::get, "/api/participant/{token}/videos/{index}", [s](const Request& req, const RouteMatch& m) {
    const auto p = require_participant(*s, m);
    const auto study = s->store->study(p.study_id);
    if (!study) throw HttpError(http::status::not_found, "unknown participant link");
    const std::string& text = m.params.at("index");
    const auto& videos = study->definition.videos;
    std::size_t i = 0;
    if (text.empty() || text.size() > 3 || !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
        (i = std::stoul(text)) >= videos.size())
      throw HttpError(http::status::not_found, "no video " + text + " in this study");
    StudyVideoSource source;
    try {
      source = resolve_video(*s, videos[i]);
    } catch (const StudyVideoError& e) {
      throw HttpError(http::status::not_found, e.what(), {{"position", i}});
    }
    if (source.external) throw HttpError(http::status::not_found, "this video is served by its own URL", {{"url", source.url}});
    return file_response(req, source.file, source.mime, "private, max-age=3600");
  });
  router.add(verb::post, "/api/participant/{token}/consent", [s](const Request& req, const RouteMatch& m) {
    return guarded([&] {
      const auto p = s->store->record_consent(m.params.at("token"));
      return json_response(req, http::status::ok, participant_view(*s, p));
    });
  });
  router.add(verb::post, "/api/participant/{token}/answers", [s](const Request& req, const RouteMatch& m) {
    const auto body = parse_body(req);
    // {"item": id, "value": v} or {"answers": [{"item": id, "value": v}, …]}
    std::vector<std::pair<std::string, double>> answers;
    auto take = [&](const json& a) {
      if (!a.is_object() || !a.contains("item") || !a["item"].is_string() || !a.contains("value") || !a["value"].is_number())
        throw HttpError(http::status::unprocessable_entity, "an answer is {\"item\": id, \"value\": number}");
      answers.emplace_back(a["item"].get<std::string>(), a["value"].get<double>());
    };
    if (body.is_object() && body.contains("answers")) {
      if (!body["answers"].is_array() || body["answers"].size() > 1000)
        throw HttpError(http::status::unprocessable_entity, "answers must be an array of at most 1000 answers");
      for (const auto& a : body["answers"]) take(a);
    } else {
      take(body);
    }
    return guarded([&] {
      // Validate every answer before storing any, so a bad batch stores nothing.
      const auto p = s->store->participant_by_token(m.params.at("token"));
      if (!p) throw HttpError(http::status::not_found, "unknown participant link");
      const auto study = s->store->study(p->study_id);
      for (const auto& [item, value] : answers) st::validate_answer(study->instrument, item, value);
      json rows = json::array();
      for (const auto& [item, value] : answers) {
        const auto row = s->store->append_answer(m.params.at("token"), item, value);
        rows.push_back({{"answer_id", row.id}, {"item", row.item_id}, {"value", row.value}, {"instrument_version", row.instrument_version},
                        {"answered_at", row.answered_at}});
      }
      return json_response(req, http::status::created, {{"saved", rows}});
    });
  });
  router.add(verb::post, "/api/participant/{token}/comment", [s](const Request& req, const RouteMatch& m) {
    const auto body = parse_body(req);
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

  // --- pages ---
  router.add(verb::get, "/study/{file}", [s](const Request& req, const RouteMatch& m) { return serve_page(*s, req, m.params.at("file")); });
}

}  // namespace startle::server::study
