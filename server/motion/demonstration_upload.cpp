#include "server/motion/demonstration_upload.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>

#include "server/http/router.hpp"

namespace startle::server {
using nlohmann::json;

namespace {

constexpr std::array<int, 6> kUploadIds{11, 12, 13, 14, 15, 16};  // MediaPipe id order
constexpr double kMinShoulderWidth = 0.10, kMaxShoulderWidth = 0.80;
constexpr double kMinSegment = 0.08, kMaxSegment = 0.70;

[[noreturn]] void bad(const std::string& message, json detail = nullptr) {
  throw HttpError(http::status::bad_request, message, std::move(detail));
}
[[noreturn]] void unprocessable(const std::string& message, json detail = nullptr) {
  throw HttpError(http::status::unprocessable_entity, message, std::move(detail));
}

double number(const json& v, const std::string& what) {
  if (!v.is_number()) bad(what + " must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) unprocessable(what + " is not finite");
  return d;
}

std::size_t index_field(const json& trim, const char* key, std::size_t fallback, std::size_t frames) {
  if (!trim.contains(key)) return fallback;
  const auto& v = trim[key];
  if (!v.is_number_integer()) bad(std::string("trim.") + key + " must be an integer frame index");
  const auto i = v.get<std::int64_t>();
  if (i < 0 || static_cast<std::size_t>(i) > frames)
    unprocessable(std::string("trim.") + key + " is outside the recording", {{"frames", frames}, {key, i}});
  return static_cast<std::size_t>(i);
}

bool safe_subject(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
  });
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

UploadLimits upload_limits(const config::Config& cfg) {
  const json& r = cfg.root.at("recorder");
  UploadLimits l;
  l.min_fps = r.at("min_fps").get<double>();
  l.max_fps = r.at("max_fps").get<double>();
  l.max_frames = r.at("max_frames").get<std::size_t>();
  l.min_duration_s = r.at("min_duration_s").get<double>();
  l.max_duration_s = r.at("max_duration_s").get<double>();
  l.max_coordinate_m = r.at("max_coordinate_m").get<double>();
  l.min_visibility = r.at("min_visibility").get<double>();
  l.fear_classes = cfg.root.at("motion").at("classes").get<std::vector<std::string>>();
  return l;
}

BodyMeasures measure_body(const motion::MotionClip& clip) {
  std::vector<double> sw, lu, lf, ru, rf;
  for (const auto& f : clip.frames) {
    sw.push_back((f.l_shoulder - f.r_shoulder).norm());
    lu.push_back((f.l_elbow - f.l_shoulder).norm());
    lf.push_back((f.l_wrist - f.l_elbow).norm());
    ru.push_back((f.r_elbow - f.r_shoulder).norm());
    rf.push_back((f.r_wrist - f.r_elbow).norm());
  }
  return {median(sw), median(lu), median(lf), median(ru), median(rf)};
}

motion::MotionClip parse_demonstration(const json& body, const UploadLimits& limits) {
  static const std::vector<std::string> known = {"fear_class", "subject", "fps",          "frames",
                                                 "trim",       "source",  "landmark_ids", "min_visibility"};
  for (auto it = body.begin(); it != body.end(); ++it)
    if (std::find(known.begin(), known.end(), it.key()) == known.end())
      bad("unknown field '" + it.key() + "'", {{"known", known}});
  for (const char* key : {"fear_class", "subject", "fps", "frames"})
    if (!body.contains(key)) bad(std::string("'") + key + "' is required");

  if (!body["fear_class"].is_string()) bad("'fear_class' must be a string");
  const std::string fear_class = body["fear_class"].get<std::string>();
  if (std::find(limits.fear_classes.begin(), limits.fear_classes.end(), fear_class) == limits.fear_classes.end())
    unprocessable("unknown fear class '" + fear_class + "'", {{"classes", limits.fear_classes}});
  if (!body["subject"].is_string()) bad("'subject' must be a string");
  const std::string subject = body["subject"].get<std::string>();
  if (!safe_subject(subject)) unprocessable("'subject' must be 1–64 letters, digits, '-' or '_'");
  std::string source;
  if (body.contains("source")) {
    if (!body["source"].is_string()) bad("'source' must be a string");
    source = body["source"].get<std::string>().substr(0, 200);
  }
  if (body.contains("landmark_ids") && body["landmark_ids"] != json(kUploadIds))
    unprocessable("'landmark_ids' must be [11, 12, 13, 14, 15, 16] (poseWorldLandmarks, in that order)");

  double min_visibility = limits.min_visibility;
  if (body.contains("min_visibility")) {
    min_visibility = number(body["min_visibility"], "'min_visibility'");
    if (min_visibility < 0 || min_visibility > 1) unprocessable("'min_visibility' must be within [0, 1]");
  }
  const double fps = number(body["fps"], "'fps'");
  if (fps < limits.min_fps || fps > limits.max_fps)
    unprocessable("'fps' is out of range", {{"min", limits.min_fps}, {"max", limits.max_fps}, {"fps", fps}});

  const json& frames = body["frames"];
  if (!frames.is_array()) bad("'frames' must be an array");
  if (frames.size() < 2) unprocessable("a demonstration needs at least 2 frames");
  if (frames.size() > limits.max_frames)
    unprocessable("too many frames", {{"max_frames", limits.max_frames}, {"frames", frames.size()}});

  std::size_t start = 0, end = frames.size();
  if (body.contains("trim")) {
    const json& trim = body["trim"];
    if (!trim.is_object()) bad("'trim' must be {\"start\": i, \"end\": j}");
    for (auto it = trim.begin(); it != trim.end(); ++it)
      if (it.key() != "start" && it.key() != "end") bad("unknown field 'trim." + it.key() + "'");
    start = index_field(trim, "start", 0, frames.size());
    end = index_field(trim, "end", frames.size(), frames.size());
    if (end < start + 2) unprocessable("the trimmed demonstration has fewer than 2 frames", {{"start", start}, {"end", end}});
  }

  // Every frame is checked (also the trimmed-off ones: a malformed upload is malformed anywhere).
  json import_frames = json::array();
  std::size_t seen = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const json& f = frames[i];
    const std::string where = "frame " + std::to_string(i);
    if (f.is_null()) {
      if (i >= start && i < end) import_frames.push_back(nullptr);
      continue;
    }
    if (!f.is_array() || f.size() != kUploadIds.size()) bad(where + " must be null or 6 landmarks [x, y, z, visibility]");
    json lm33 = json::array();
    for (int k = 0; k < 33; ++k) lm33.push_back(nullptr);
    for (std::size_t k = 0; k < kUploadIds.size(); ++k) {
      const json& p = f[k];
      const std::string what = where + " landmark " + std::to_string(kUploadIds[k]);
      if (!p.is_array() || p.size() != 4) bad(what + " must be [x, y, z, visibility]");
      std::array<double, 4> v{};
      for (std::size_t c = 0; c < 4; ++c) v[c] = number(p[c], what);
      for (std::size_t c = 0; c < 3; ++c)
        if (std::abs(v[c]) > limits.max_coordinate_m)
          unprocessable(what + " is implausibly far from the hips", {{"max_coordinate_m", limits.max_coordinate_m}});
      if (v[3] < 0 || v[3] > 1) unprocessable(what + ": visibility must be within [0, 1]");
      lm33[kUploadIds[k]] = json::array({v[0], v[1], v[2], v[3]});
    }
    if (i >= start && i < end) {
      ++seen;
      import_frames.push_back(std::move(lm33));
    }
  }
  if (seen == 0) unprocessable("no person was found in any frame of the demonstration");

  motion::MediaPipeImportOptions options;
  options.fear_class = fear_class;
  options.subject = subject;
  options.min_visibility = min_visibility;
  motion::MotionClip clip;
  try {
    clip = motion::import_mediapipe_pose_json(json{{"fps", fps}, {"frames", std::move(import_frames)}}, "upload", options);
  } catch (const motion::MotionDataError& e) {
    // e.g. a joint occluded in every frame (a back view): its positions would be pure guesses.
    unprocessable(e.what(), {{"min_visibility", min_visibility},
                             {"hint", "joints seen with less visibility are masked; a lower min_visibility keeps "
                                      "MediaPipe's estimates of occluded joints"}});
  }
  const double duration = clip.duration_s();
  if (duration < limits.min_duration_s || duration > limits.max_duration_s)
    unprocessable("the demonstration's duration is out of range",
                  {{"duration_s", duration}, {"min", limits.min_duration_s}, {"max", limits.max_duration_s}});
  const auto m = measure_body(clip);
  const json measures = {{"shoulder_width_m", m.shoulder_width}, {"l_upper_arm_m", m.l_upper}, {"l_forearm_m", m.l_fore},
                         {"r_upper_arm_m", m.r_upper}, {"r_forearm_m", m.r_fore}};
  if (m.shoulder_width < kMinShoulderWidth || m.shoulder_width > kMaxShoulderWidth)
    unprocessable("implausible shoulder width", measures);
  for (double s : {m.l_upper, m.l_fore, m.r_upper, m.r_fore})
    if (s < kMinSegment || s > kMaxSegment) unprocessable("implausible arm segment length", measures);
  clip.source = "recorder" + (source.empty() ? std::string() : ":" + source) + " frames " + std::to_string(start) + "–" +
                std::to_string(end) + " of " + std::to_string(frames.size()) + ", " + std::to_string(seen) +
                " with a person, joints masked below visibility " +
                std::to_string(min_visibility).substr(0, 4);
  return clip;
}

}  // namespace startle::server
