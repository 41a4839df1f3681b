// The user-study HTTP API (studies, participant links, participant answers, results and
// exports) and the /study/ pages. Operator endpoints call `is_operator`; participant endpoints
// are reachable only through the participant's own token.
#pragma once
#include <filesystem>
#include <functional>
#include <memory>

#include "core/config/config_loader.hpp"
#include "server/http/router.hpp"
#include "server/study/study_video_source.hpp"

namespace startle::server::study {

struct StudyRoutesOptions {
  std::filesystem::path database;        // SQLite file
  std::filesystem::path instrument_dir;  // config/instruments
  std::filesystem::path web_dir;         // web/study
  std::size_t max_participants_per_request = 500;
  // How a study's videos are found (trial / survey videos); unset: only outside http(s) URLs
  // are accepted, since nothing on this server can be checked.
  StudyVideoResolver resolve_video;
};

// From the `study` and `server` config sections.
StudyRoutesOptions study_routes_options(const config::Config& cfg);

// True when the request carries the operator's credentials.
using OperatorCheck = std::function<bool(const Request&)>;

// Until the server's own operator authentication is wired in: accepts `Authorization: Bearer
// <token>` where the token is server.operator_token, else $STARTLE_TOKEN; with neither set,
// no request is the operator's (operator endpoints answer 401).
OperatorCheck bearer_token_check(const config::Config& cfg);

// Registers every /api/instruments, /api/studies, /api/participant and /study/ route. A study's
// videos are checked at creation (422 naming `definition.videos[i].<source>` when one plays
// nothing) and served to participants at /api/participant/{token}/videos/{i} (Range, ETag).
void add_study_routes(Router& router, const StudyRoutesOptions& options, OperatorCheck is_operator);

}  // namespace startle::server::study
