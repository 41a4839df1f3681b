#include "core/config/schema_validator.hpp"

#include <algorithm>

#include "core/config/config_error.hpp"

namespace startle::config {
namespace {

using nlohmann::json;

std::string join_path(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string type_name(const json& v) {
  switch (v.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return "boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned: return "integer";
    case json::value_t::number_float: return "number";
    case json::value_t::string: return "string";
    case json::value_t::array: return "array";
    case json::value_t::object: return "object";
    default: return "value";
  }
}

bool has_type(const json& v, const std::string& t) {
  if (t == "object") return v.is_object();
  if (t == "array") return v.is_array();
  if (t == "string") return v.is_string();
  if (t == "boolean") return v.is_boolean();
  if (t == "null") return v.is_null();
  if (t == "integer") {
    if (v.is_number_integer()) return true;
    return v.is_number_float() && v.get<double>() == static_cast<double>(static_cast<long long>(v.get<double>()));
  }
  if (t == "number") return v.is_number();
  throw std::logic_error("schema uses unknown type '" + t + "'");
}

std::string describe(const json& v) {
  std::string s = v.dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

class Validator {
 public:
  explicit Validator(const ValidationContext& ctx) : ctx_(ctx) {}

  json run(const json& value, const json& schema, const std::string& path, bool from_default) const {
    check_type(value, schema, path);
    if (schema.contains("enum")) check_enum(value, schema["enum"], path);
    if (value.is_number()) check_range(value.get<double>(), schema, path);
    if (value.is_string()) return string_value(value, schema, path, from_default);
    if (value.is_array()) return array_value(value, schema, path, from_default);
    if (value.is_object()) return object_value(value, schema, path, from_default);
    return value;
  }

 private:
  void fail(const std::string& path, const std::string& reason) const {
    throw ConfigError(ctx_.file, path, reason);
  }

  void check_type(const json& value, const json& schema, const std::string& path) const {
    if (!schema.contains("type")) return;
    const json& t = schema["type"];
    std::vector<std::string> allowed;
    if (t.is_string()) allowed.push_back(t.get<std::string>());
    else for (const auto& x : t) allowed.push_back(x.get<std::string>());
    for (const auto& a : allowed)
      if (has_type(value, a)) return;
    std::string expected;
    for (size_t i = 0; i < allowed.size(); ++i) expected += (i ? " or " : "") + allowed[i];
    fail(path, "expected " + expected + ", got " + type_name(value) + " " + describe(value));
  }

  void check_enum(const json& value, const json& options, const std::string& path) const {
    if (std::find(options.begin(), options.end(), value) != options.end()) return;
    std::string list;
    for (size_t i = 0; i < options.size(); ++i) list += (i ? ", " : "") + options[i].dump();
    fail(path, "expected one of " + list + ", got " + describe(value));
  }

  void check_range(double v, const json& schema, const std::string& path) const {
    if (schema.contains("minimum") && v < schema["minimum"].get<double>())
      fail(path, "must be >= " + schema["minimum"].dump() + ", got " + json(v).dump());
    if (schema.contains("maximum") && v > schema["maximum"].get<double>())
      fail(path, "must be <= " + schema["maximum"].dump() + ", got " + json(v).dump());
  }

  json string_value(const json& value, const json& schema, const std::string& path, bool from_default) const {
    const auto s = value.get<std::string>();
    if (schema.contains("minLength") && s.size() < schema["minLength"].get<size_t>())
      fail(path, "must be at least " + schema["minLength"].dump() + " characters long");
    if (schema.value("format", "") == "path" && !s.empty()) {
      std::filesystem::path p(s);
      if (p.is_relative()) p = (from_default ? ctx_.default_base : ctx_.path_base) / p;
      return p.lexically_normal().string();
    }
    return value;
  }

  json array_value(const json& value, const json& schema, const std::string& path, bool from_default) const {
    if (schema.contains("minItems") && value.size() < schema["minItems"].get<size_t>())
      fail(path, "needs at least " + schema["minItems"].dump() + " items, got " + std::to_string(value.size()));
    if (schema.contains("maxItems") && value.size() > schema["maxItems"].get<size_t>())
      fail(path, "takes at most " + schema["maxItems"].dump() + " items, got " + std::to_string(value.size()));
    json out = json::array();
    for (size_t i = 0; i < value.size(); ++i) {
      const std::string item_path = path + "[" + std::to_string(i) + "]";
      out.push_back(schema.contains("items") ? run(value[i], schema["items"], item_path, from_default) : value[i]);
    }
    return out;
  }

  json object_value(const json& value, const json& schema, const std::string& path, bool from_default) const {
    const json empty = json::object();
    const json& props = schema.contains("properties") ? schema["properties"] : empty;
    const json additional = schema.value("additionalProperties", json(false));
    json out = json::object();
    for (const auto& [key, v] : value.items()) {
      const std::string key_path = join_path(path, key);
      if (props.contains(key)) {
        out[key] = run(v, props[key], key_path, from_default);
      } else if (additional.is_object()) {
        out[key] = run(v, additional, key_path, from_default);
      } else if (additional == json(true)) {
        out[key] = v;
      } else {
        std::string known;
        for (const auto& [k, unused] : props.items()) known += (known.empty() ? "" : ", ") + k;
        fail(key_path, "unknown key" + (known.empty() ? std::string() : " (known: " + known + ")"));
      }
    }
    for (const auto& [key, sub] : props.items()) {
      if (out.contains(key)) continue;
      const std::string key_path = join_path(path, key);
      if (sub.contains("default")) {
        out[key] = run(sub["default"], sub, key_path, true);
      } else if (sub.value("type", json()) == "object" && !has_required(sub)) {
        // An omitted section whose members all have defaults is filled in whole.
        out[key] = run(json::object(), sub, key_path, true);
      }
    }
    if (schema.contains("required"))
      for (const auto& r : schema["required"])
        if (!out.contains(r.get<std::string>())) fail(join_path(path, r.get<std::string>()), "is required");
    return out;
  }

  static bool has_required(const json& schema) {
    return schema.contains("required") && !schema["required"].empty();
  }

  const ValidationContext& ctx_;
};

}  // namespace

json validate(const json& document, const json& schema, const ValidationContext& ctx) {
  return Validator(ctx).run(document, schema, "", false);
}

}  // namespace startle::config
