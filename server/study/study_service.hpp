// What the study routes share: the instruments, the study store, the operator check and the
// video resolver, plus the request helpers both the operator routes (study_routes.cpp) and
// the participant routes (participant_routes.cpp) use.
#pragma once
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/study/instrument.hpp"
#include "core/study/study_store.hpp"
#include "server/study/study_routes.hpp"

namespace startle::server::study {

struct StudyService {
  StudyRoutesOptions options;
  std::map<std::string, startle::study::Instrument> instruments;
  std::unique_ptr<startle::study::StudyStore> store;
  OperatorCheck is_operator;
};

void require_operator(const StudyService& s, const Request& req);
// The body as JSON (400 when empty or malformed).
nlohmann::json parse_study_body(const Request& req);
// A query parameter, percent-decoded ("" when absent).
std::string query_param(const std::string& query, const std::string& key);
// A video index of `count` videos from a path or query value: nullopt for "", 404 otherwise
// when it is not a small number below count.
std::optional<std::size_t> parse_video_index(const std::string& text, std::size_t count);
Response ordered_response(const Request& req, http::status status, const nlohmann::ordered_json& body);

// A study video's source (StudyVideoError when it plays nothing).
StudyVideoSource resolve_video(const StudyService& s, const startle::study::StudyVideo& video);

// Maps the store's refusals onto HTTP statuses: not_found 404, conflict 409, invalid and bad
// instruments 422.
template <typename F>
auto guarded(F&& f) {
  try {
    return f();
  } catch (const startle::study::StudyError& e) {
    switch (e.kind) {
      case startle::study::StudyError::Kind::not_found: throw HttpError(http::status::not_found, e.what());
      case startle::study::StudyError::Kind::conflict: throw HttpError(http::status::conflict, e.what());
      case startle::study::StudyError::Kind::invalid: break;
    }
    throw HttpError(http::status::unprocessable_entity, e.what());
  } catch (const startle::study::InstrumentError& e) {
    throw HttpError(http::status::unprocessable_entity, e.what());
  }
}

// /api/participant/{token}… : the page data, videos, consent, watched, answers, comment, submit.
void add_participant_routes(Router& router, const std::shared_ptr<StudyService>& service);

}  // namespace startle::server::study
