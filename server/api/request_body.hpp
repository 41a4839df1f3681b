// Reading request bodies for the REST routes: JSON objects with typed field access that turns
// every mistake into a 4xx JSON error, and multipart/form-data uploads (sound, photos).
#pragma once
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "server/http/router.hpp"

namespace startle::server {

// The body as a JSON object: 415 unless Content-Type is application/json, 400 for malformed
// JSON or a non-object. An empty body is an empty object when `allow_empty`.
nlohmann::json json_body(const Request& req, bool allow_empty = false);

// Any JSON text from a request (a multipart field, a raw body): 400 naming `what` when it is
// malformed or nested deeper than util::kMaxJsonDepth.
nlohmann::json json_text(const std::string& text, const std::string& what);

// Typed fields of a JSON object (400 naming the field on a wrong type or missing value).
std::string required_string(const nlohmann::json& body, const std::string& key);
std::optional<std::string> optional_string(const nlohmann::json& body, const std::string& key);
std::optional<double> optional_number(const nlohmann::json& body, const std::string& key, double min, double max);
std::optional<std::int64_t> optional_integer(const nlohmann::json& body, const std::string& key, std::int64_t min,
                                             std::int64_t max);

// A number sent as text (a form field, a query parameter): 400 naming `name` when it is not a
// whole number text or lies outside [min, max].
double parse_double_field(const std::string& name, const std::string& text, double min, double max);

struct FormPart {
  std::string name;
  std::string filename;  // empty for plain fields
  std::string content_type;
  std::string data;
};

// Parses multipart/form-data (400 on a malformed body, 415 for another content type).
std::vector<FormPart> multipart_body(const Request& req);
const FormPart* find_part(const std::vector<FormPart>& parts, const std::string& name);

bool is_multipart(const Request& req);

}  // namespace startle::server
