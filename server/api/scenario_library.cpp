#include "server/api/scenario_library.hpp"

#include "core/util/json_limits.hpp"

#include <fstream>
#include <sstream>

#include "core/config/config_error.hpp"
#include "core/pipeline/scenario.hpp"
#include "core/store/store.hpp"
#include "server/http/router.hpp"

namespace startle::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::size_t kMaxScenarioJson = 256 * 1024;
constexpr std::size_t kMaxUpload = 32 * 1024 * 1024;

std::optional<json> read_json(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return std::nullopt;
  std::stringstream ss;
  ss << in.rdbuf();
  auto parsed = util::parse_json_limited(ss.str());
  if (!parsed.ok()) return std::nullopt;
  return std::move(parsed.value);
}

void write_atomically(const fs::path& file, const std::string& bytes) {
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, file);
}

// File references a scenario may carry (sound, photos); relative ones must exist in its folder.
void collect_refs(const json& j, std::vector<std::string>& out) {
  static const std::vector<std::string> keys = {"sound", "photo", "image", "file"};
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (it.value().is_string() && std::find(keys.begin(), keys.end(), it.key()) != keys.end())
        out.push_back(it.value().get<std::string>());
      else collect_refs(it.value(), out);
    }
  } else if (j.is_array()) {
    for (const auto& v : j) collect_refs(v, out);
  }
}

// "scene.objects[0].object" → "/scene/objects/0/object"
std::string pointer_of(const std::string& dotted) {
  std::string out;
  std::string part;
  auto flush = [&] {
    if (part.empty()) return;
    out += "/";
    for (char c : part) out += c == '~' ? std::string("~0") : c == '/' ? std::string("~1") : std::string(1, c);
    part.clear();
  };
  for (char c : dotted) {
    if (c == '.' || c == '[' || c == ']') flush();
    else part += c;
  }
  flush();
  return out;
}

json summary(const std::string& name, const std::string& source, const fs::path& file, const json& s) {
  json out = {{"name", name}, {"source", source}, {"file", file.string()}};
  for (const char* k : {"description", "expected_verdict", "sound", "azimuth_deg"})
    if (s.is_object() && s.contains(k)) out[k] = s[k];
  return out;
}

}  // namespace

json ScenarioVocabulary::to_json() const {
  json verdicts = objects;
  verdicts.push_back("not in view");
  return {{"sound_classes", sound_classes}, {"objects", objects}, {"verdicts", verdicts}};
}

ScenarioLibrary::ScenarioLibrary(fs::path builtin_dir, fs::path user_dir, ScenarioVocabulary vocabulary)
    : builtin_dir_(std::move(builtin_dir)), user_dir_(std::move(user_dir)), vocabulary_(std::move(vocabulary)) {}

void ScenarioLibrary::validate(const std::string& name, const json& scenario) const {
  auto refuse = [](const std::string& field, const std::string& reason, const json& value, const json& allowed = nullptr) {
    json detail = {{"field", field}, {"reason", reason}, {"value", util::printable_json(value)}};
    if (!allowed.is_null()) detail["allowed"] = allowed;
    throw HttpError(http::status::unprocessable_entity, "invalid scenario: " + field + ": " + reason, std::move(detail));
  };
  if (!scenario.is_object()) refuse("", "a scenario must be a JSON object", nullptr);
  if (scenario.contains("name") && scenario["name"] != name)
    refuse("name", "must be the scenario's name in the URL (\"" + name + "\")", scenario["name"]);
  json doc = scenario;
  doc["name"] = name;
  try {
    // Paths resolve against a folder that does not exist yet; the schema does not open files.
    pipeline::parse_scenario(doc, "scenario " + name, user_dir_ / name);
  } catch (const config::ConfigError& e) {
    json value = nullptr;
    try {
      value = doc.at(json::json_pointer(pointer_of(e.json_path())));
    } catch (const std::exception&) {
    }
    refuse(e.json_path(), e.reason(), value);
  }
  auto known = [](const std::vector<std::string>& v, const std::string& x) { return std::find(v.begin(), v.end(), x) != v.end(); };
  const std::string sound_class = doc["sound"]["class"];
  if (!vocabulary_.sound_classes.empty() && !known(vocabulary_.sound_classes, sound_class))
    refuse("sound.class", "not a class of the sound classifier", sound_class, vocabulary_.sound_classes);
  if (!vocabulary_.objects.empty()) {
    const auto& objects = doc["scene"]["objects"];
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const std::string o = objects[i]["object"];
      if (!known(vocabulary_.objects, o))
        refuse("scene.objects[" + std::to_string(i) + "].object", "the detector cannot report this object", o,
               vocabulary_.objects);
    }
    const std::string v = doc["expected_verdict"];
    if (v != "not in view" && !known(vocabulary_.objects, v))
      refuse("expected_verdict", "must be an object the detector can report or \"not in view\"", v,
             vocabulary_.to_json()["verdicts"]);
  }
}

bool ScenarioLibrary::valid_name(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name)
    if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_' ||
          c == '-'))
      return false;
  return true;
}

std::optional<fs::path> ScenarioLibrary::file_of(const std::string& name) const {
  if (!valid_name(name)) return std::nullopt;
  std::error_code ec;
  const fs::path user = user_dir_ / name / "scenario.json";
  if (fs::is_regular_file(user, ec)) return user;
  const fs::path builtin = builtin_dir_ / (name + ".json");
  if (fs::is_regular_file(builtin, ec)) return builtin;
  return std::nullopt;
}

json ScenarioLibrary::list() const {
  std::lock_guard lock(mutex_);
  json out = json::array();
  std::error_code ec;
  std::vector<std::string> seen;
  if (fs::is_directory(user_dir_, ec)) {
    for (const auto& d : fs::directory_iterator(user_dir_, ec)) {
      const auto name = d.path().filename().string();
      const auto file = d.path() / "scenario.json";
      if (!valid_name(name) || !fs::is_regular_file(file, ec)) continue;
      out.push_back(summary(name, "user", file, read_json(file).value_or(json::object())));
      seen.push_back(name);
    }
  }
  if (fs::is_directory(builtin_dir_, ec)) {
    for (const auto& f : fs::directory_iterator(builtin_dir_, ec)) {
      if (f.path().extension() != ".json") continue;
      const auto name = f.path().stem().string();
      if (!valid_name(name) || std::find(seen.begin(), seen.end(), name) != seen.end()) continue;
      out.push_back(summary(name, "builtin", f.path(), read_json(f.path()).value_or(json::object())));
    }
  }
  std::sort(out.begin(), out.end(), [](const json& a, const json& b) { return a["name"] < b["name"]; });
  return out;
}

std::optional<json> ScenarioLibrary::get(const std::string& name) const {
  const auto file = file_of(name);
  if (!file) return std::nullopt;
  const bool user = file->parent_path().parent_path() == user_dir_;
  auto s = read_json(*file);
  if (!s) throw HttpError(http::status::internal_server_error, "scenario file is not valid JSON", {{"file", file->string()}});
  json files = json::array();
  if (user) {
    std::error_code ec;
    for (const auto& f : fs::directory_iterator(file->parent_path(), ec))
      if (f.path().filename() != "scenario.json") files.push_back(f.path().filename().string());
  }
  return json{{"name", name}, {"source", user ? "user" : "builtin"}, {"file", file->string()}, {"scenario", *s},
              {"files", files}};
}

bool ScenarioLibrary::put(const std::string& name, const json& scenario, const std::vector<FormPart>& files) {
  if (!valid_name(name))
    throw HttpError(http::status::bad_request, "bad scenario name", "use 1-64 of a-z, 0-9, '_' and '-'");
  if (!scenario.is_object()) throw HttpError(http::status::bad_request, "a scenario must be a JSON object");
  const std::string text = scenario.dump(2);
  if (text.size() > kMaxScenarioJson)
    throw HttpError(http::status::payload_too_large, "scenario JSON too large", {{"limit_bytes", kMaxScenarioJson}});
  std::lock_guard lock(mutex_);
  std::error_code ec;
  if (fs::is_regular_file(builtin_dir_ / (name + ".json"), ec))
    throw HttpError(http::status::conflict, "a built-in scenario has this name; choose another");
  validate(name, scenario);
  for (const auto& f : files) {
    if (!store::is_safe_name(f.filename) || f.filename == "scenario.json")
      throw HttpError(http::status::bad_request, "bad uploaded file name", {{"filename", f.filename}});
    if (f.data.size() > kMaxUpload)
      throw HttpError(http::status::payload_too_large, "uploaded file too large", {{"limit_bytes", kMaxUpload}});
  }
  const fs::path dir = user_dir_ / name;
  std::vector<std::string> refs;
  collect_refs(scenario, refs);
  for (const auto& r : refs) {
    const fs::path p(r);
    if (p.is_absolute()) continue;  // a file installed elsewhere (e.g. a Debian package's sound)
    const bool uploaded = std::any_of(files.begin(), files.end(), [&](const FormPart& f) { return f.filename == r; });
    if (!store::is_safe_name(r) || (!uploaded && !fs::is_regular_file(dir / p, ec)))
      throw HttpError(http::status::bad_request, "scenario references a file that was not uploaded", {{"file", r}});
  }
  const bool created = !fs::exists(dir / "scenario.json", ec);
  fs::create_directories(dir);
  for (const auto& f : files) write_atomically(dir / f.filename, f.data);
  write_atomically(dir / "scenario.json", text);
  return created;
}

bool ScenarioLibrary::remove(const std::string& name) {
  if (!valid_name(name)) return false;
  std::lock_guard lock(mutex_);
  std::error_code ec;
  if (fs::is_regular_file(user_dir_ / name / "scenario.json", ec)) {
    fs::remove_all(user_dir_ / name, ec);
    return !ec;
  }
  if (fs::is_regular_file(builtin_dir_ / (name + ".json"), ec))
    throw HttpError(http::status::conflict, "built-in scenarios cannot be deleted");
  return false;
}

std::optional<fs::path> ScenarioLibrary::user_file(const std::string& name, const std::string& file) const {
  if (!valid_name(name) || !store::is_safe_name(file)) return std::nullopt;
  const fs::path p = user_dir_ / name / file;
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  return p;
}

}  // namespace startle::server
