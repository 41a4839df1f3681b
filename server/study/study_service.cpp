#include "server/study/study_service.hpp"

#include <algorithm>
#include <cctype>
#include <sstream>

#include "server/api/request_body.hpp"

namespace startle::server::study {
namespace {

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

}  // namespace

void require_operator(const StudyService& s, const Request& req) {
  if (!s.is_operator || !s.is_operator(req))
    throw HttpError(http::status::unauthorized, "this endpoint needs the operator token");
}

nlohmann::json parse_study_body(const Request& req) {
  if (req.body().empty()) throw HttpError(http::status::bad_request, "a JSON body is required");
  return json_text(req.body(), "the body");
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

std::optional<std::size_t> parse_video_index(const std::string& text, std::size_t count) {
  if (text.empty()) return std::nullopt;
  const bool digits = text.size() <= 3 && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!digits || std::stoul(text) >= count) throw HttpError(http::status::not_found, "no video " + text + " in this study");
  return std::stoul(text);
}

Response ordered_response(const Request& req, http::status status, const nlohmann::ordered_json& body) {
  Response res{status, req.version()};
  res.set(http::field::content_type, "application/json");
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  res.body() = body.dump();
  res.prepare_payload();
  return res;
}

// Without a resolver only outside URLs can be checked (they are not).
StudyVideoSource resolve_video(const StudyService& s, const startle::study::StudyVideo& v) {
  if (s.options.resolve_video) return s.options.resolve_video(v);
  if (v.trial.empty() && v.survey_video.empty() && (v.url.rfind("http://", 0) == 0 || v.url.rfind("https://", 0) == 0))
    return {true, v.url, {}, ""};
  const std::string field = !v.trial.empty() ? "trial" : !v.survey_video.empty() ? "survey_video" : "url";
  throw StudyVideoError(field, "this server serves no stored videos");
}

}  // namespace startle::server::study
