#include "server/api/request_body.hpp"

#include <algorithm>
#include <cctype>

#include "core/util/json_limits.hpp"

namespace startle::server {
using nlohmann::json;

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

std::string media_type(const Request& req) {
  const std::string ct = lower(req[http::field::content_type]);
  const auto semi = ct.find(';');
  std::string t = ct.substr(0, semi);
  while (!t.empty() && t.back() == ' ') t.pop_back();
  return t;
}

[[noreturn]] void bad(const std::string& message, const json& detail = nullptr) {
  throw HttpError(http::status::bad_request, message, detail);
}

}  // namespace

json json_body(const Request& req, bool allow_empty) {
  if (req.body().empty() && allow_empty) return json::object();
  const auto type = media_type(req);
  if (type != "application/json")
    throw HttpError(http::status::unsupported_media_type, "expected Content-Type: application/json",
                    {{"content_type", std::string(req[http::field::content_type])}});
  auto parsed = util::parse_json_limited(req.body());
  if (parsed.too_deep) bad(parsed.error, {{"max_depth", util::kMaxJsonDepth}});
  if (!parsed.ok()) bad("malformed JSON body", parsed.error);
  if (!parsed.value.is_object()) bad("the JSON body must be an object");
  return std::move(parsed.value);
}

std::string required_string(const json& body, const std::string& key) {
  if (!body.contains(key)) bad("missing field '" + key + "'");
  if (!body[key].is_string()) bad("field '" + key + "' must be a string");
  return body[key].get<std::string>();
}

std::optional<std::string> optional_string(const json& body, const std::string& key) {
  if (!body.contains(key) || body[key].is_null()) return std::nullopt;
  if (!body[key].is_string()) bad("field '" + key + "' must be a string");
  return body[key].get<std::string>();
}

std::optional<double> optional_number(const json& body, const std::string& key, double min, double max) {
  if (!body.contains(key) || body[key].is_null()) return std::nullopt;
  if (!body[key].is_number()) bad("field '" + key + "' must be a number");
  const double v = body[key].get<double>();
  if (!(v >= min && v <= max)) bad("field '" + key + "' out of range", {{"min", min}, {"max", max}});
  return v;
}

std::optional<std::int64_t> optional_integer(const json& body, const std::string& key, std::int64_t min,
                                             std::int64_t max) {
  if (!body.contains(key) || body[key].is_null()) return std::nullopt;
  if (!body[key].is_number_integer()) bad("field '" + key + "' must be an integer");
  const auto v = body[key].get<std::int64_t>();
  if (v < min || v > max) bad("field '" + key + "' out of range", {{"min", min}, {"max", max}});
  return v;
}

double parse_double_field(const std::string& name, const std::string& text, double min, double max) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) throw HttpError(http::status::bad_request, "'" + name + "' must be a number");
  if (!(v >= min && v <= max))
    throw HttpError(http::status::bad_request, "'" + name + "' out of range", {{"min", min}, {"max", max}});
  return v;
}

bool is_multipart(const Request& req) { return media_type(req) == "multipart/form-data"; }

std::vector<FormPart> multipart_body(const Request& req) {
  if (!is_multipart(req))
    throw HttpError(http::status::unsupported_media_type, "expected Content-Type: multipart/form-data",
                    {{"content_type", std::string(req[http::field::content_type])}});
  const std::string ct(req[http::field::content_type]);
  const auto bpos = lower(ct).find("boundary=");
  if (bpos == std::string::npos) bad("multipart body without a boundary");
  std::string boundary = ct.substr(bpos + 9);
  if (const auto semi = boundary.find(';'); semi != std::string::npos) boundary.resize(semi);
  if (boundary.size() >= 2 && boundary.front() == '"' && boundary.back() == '"')
    boundary = boundary.substr(1, boundary.size() - 2);
  if (boundary.empty() || boundary.size() > 70) bad("bad multipart boundary");

  const std::string& body = req.body();
  const std::string delim = "--" + boundary;
  std::vector<FormPart> parts;
  std::size_t pos = body.find(delim);
  if (pos == std::string::npos) bad("multipart body without its boundary");
  for (;;) {
    pos += delim.size();
    if (body.compare(pos, 2, "--") == 0) break;  // closing delimiter
    if (body.compare(pos, 2, "\r\n") != 0) bad("malformed multipart delimiter");
    pos += 2;
    const auto header_end = body.find("\r\n\r\n", pos);
    if (header_end == std::string::npos) bad("multipart part without headers end");
    FormPart part;
    std::size_t line_start = pos;
    while (line_start < header_end) {
      auto line_end = body.find("\r\n", line_start);
      if (line_end == std::string::npos || line_end > header_end) line_end = header_end;
      const std::string line = body.substr(line_start, line_end - line_start);
      const auto colon = line.find(':');
      if (colon == std::string::npos) bad("malformed multipart header", line.substr(0, 80));
      const std::string name = lower(line.substr(0, colon));
      std::string value = line.substr(colon + 1);
      while (!value.empty() && value.front() == ' ') value.erase(0, 1);
      if (name == "content-disposition") {
        auto param = [&](const std::string& key) -> std::string {
          // The key must start a parameter ("name" must not match inside "filename").
          const std::string lv = lower(value);
          std::size_t k = lv.find(key + "=\"");
          while (k != std::string::npos && k > 0 && std::isalpha(static_cast<unsigned char>(lv[k - 1])))
            k = lv.find(key + "=\"", k + 1);
          if (k == std::string::npos) return {};
          const auto start = k + key.size() + 2;
          const auto end = value.find('"', start);
          if (end == std::string::npos) bad("malformed Content-Disposition");
          return value.substr(start, end - start);
        };
        part.name = param("name");
        part.filename = param("filename");
      } else if (name == "content-type") {
        part.content_type = value;
      }
      line_start = line_end + 2;
    }
    const auto data_start = header_end + 4;
    const auto next = body.find("\r\n" + delim, data_start);
    if (next == std::string::npos) bad("multipart part without a closing boundary");
    part.data = body.substr(data_start, next - data_start);
    if (part.name.empty()) bad("multipart part without a name");
    parts.push_back(std::move(part));
    pos = next + 2;
    if (parts.size() > 64) bad("too many multipart parts (max 64)");
  }
  return parts;
}

json json_text(const std::string& text, const std::string& what) {
  auto parsed = util::parse_json_limited(text);
  if (parsed.too_deep) bad(what + ": " + parsed.error, {{"max_depth", util::kMaxJsonDepth}});
  if (!parsed.ok()) bad(what + " is not valid JSON", parsed.error);
  return std::move(parsed.value);
}

const FormPart* find_part(const std::vector<FormPart>& parts, const std::string& name) {
  for (const auto& p : parts)
    if (p.name == name) return &p;
  return nullptr;
}

}  // namespace startle::server
