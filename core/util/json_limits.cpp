#include "core/util/json_limits.hpp"

#include <cstdio>

namespace startle::util {
using nlohmann::json;

std::size_t json_nesting_depth(std::string_view text, std::size_t limit) {
  std::size_t depth = 0, deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;  // the escaped character cannot end the string
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    else if (c == '[' || c == '{') {
      if (++depth > deepest) deepest = depth;
      if (deepest > limit) return deepest;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

JsonParse parse_json_limited(std::string_view text, std::size_t max_depth) {
  JsonParse out;
  if (json_nesting_depth(text, max_depth) > max_depth) {
    out.value = json(json::value_t::discarded);
    out.too_deep = true;
    out.error = "JSON nested deeper than " + std::to_string(max_depth) + " levels";
    return out;
  }
  try {
    out.value = json::parse(text);
  } catch (const json::exception& e) {
    out.value = json(json::value_t::discarded);
    // nlohmann's message quotes the bytes it choked on ("last read: '\xff'").
    out.error = printable(e.what(), 300);
  }
  return out;
}

namespace {

// Length of the valid UTF-8 sequence starting at s[i], or 0 if it is not one.
std::size_t utf8_sequence(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  std::size_t n = 0;
  unsigned lo = 0x80, hi = 0xBF;
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) n = 2;
  else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;  // no UTF-16 surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k)
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  return n;
}

}  // namespace

std::string printable(std::string_view raw, std::size_t max_bytes) {
  std::string out;
  out.reserve(std::min(raw.size(), max_bytes) + 8);
  for (std::size_t i = 0; i < raw.size();) {
    if (out.size() >= max_bytes) {
      out += "…";
      break;
    }
    const auto c = static_cast<unsigned char>(raw[i]);
    const std::size_t n = utf8_sequence(raw, i);
    if (n == 0 || (n == 1 && (c < 0x20 || c == 0x7F) && c != '\t')) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", c);
      out += hex;
      ++i;
    } else {
      out.append(raw.substr(i, n));
      i += n;
    }
  }
  return out;
}

json printable_json(const json& j, std::size_t max_bytes) {
  // Error details are small documents built by us; their depth is bounded by our own code.
  if (j.is_string()) return printable(j.get_ref<const std::string&>(), max_bytes);
  if (j.is_array()) {
    json out = json::array();
    for (const auto& v : j) out.push_back(printable_json(v, max_bytes));
    return out;
  }
  if (j.is_object()) {
    json out = json::object();
    for (auto it = j.begin(); it != j.end(); ++it) out[printable(it.key(), max_bytes)] = printable_json(it.value(), max_bytes);
    return out;
  }
  return j;
}

std::string dump_safe(const json& j, int indent) { return j.dump(indent, ' ', false, json::error_handler_t::replace); }

}  // namespace startle::util
