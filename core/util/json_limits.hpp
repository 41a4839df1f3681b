// Untrusted JSON and text, made safe before they reach nlohmann or an error message:
// nesting depth is checked on the raw text (deep documents overflow the stack in recursive
// code such as dump(), copies and schema validation, even where parsing itself would survive),
// and bytes echoed back to a client are made valid UTF-8 so that serialising the reply cannot
// throw (nlohmann's type_error.316).
#pragma once
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace startle::util {

inline constexpr std::size_t kMaxJsonDepth = 64;

// The deepest nesting of arrays and objects in `text`, counting brackets outside strings (so it
// needs no parse and no recursion). Counting stops at `limit + 1`: the result is only exact up to
// the limit. Malformed text is counted as far as it goes; the parser reports what is wrong.
std::size_t json_nesting_depth(std::string_view text, std::size_t limit = kMaxJsonDepth);

struct JsonParse {
  nlohmann::json value;  // discarded unless ok()
  std::string error;     // empty on success; else a message safe to show (valid UTF-8)
  bool too_deep = false;
  bool ok() const { return error.empty(); }
};

// json::parse without exceptions, refusing documents nested deeper than `max_depth`.
JsonParse parse_json_limited(std::string_view text, std::size_t max_depth = kMaxJsonDepth);

// `raw` as valid UTF-8 of at most `max_bytes` (+ "…"): invalid sequences and control characters
// become \xNN, so a message can quote what a client sent without carrying its raw bytes.
std::string printable(std::string_view raw, std::size_t max_bytes = 200);

// Every string (and key) in `j` made printable(); for error details built from request data.
nlohmann::json printable_json(const nlohmann::json& j, std::size_t max_bytes = 200);

// dump() that never throws on invalid UTF-8 (replaces it with U+FFFD).
std::string dump_safe(const nlohmann::json& j, int indent = -1);

}  // namespace startle::util
