#include "models/motion/motion_clip.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace startle::motion {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using kinematics::HumanArmFrame;

constexpr std::array<int, 6> kLandmarkIds{11, 13, 15, 12, 14, 16};
constexpr std::size_t kMaxFrames = 1'000'000;

std::array<Eigen::Vector3d*, 6> points(HumanArmFrame& f) {
  return {&f.l_shoulder, &f.l_elbow, &f.l_wrist, &f.r_shoulder, &f.r_elbow, &f.r_wrist};
}
std::array<const Eigen::Vector3d*, 6> points(const HumanArmFrame& f) {
  return {&f.l_shoulder, &f.l_elbow, &f.l_wrist, &f.r_shoulder, &f.r_elbow, &f.r_wrist};
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw MotionDataError(file.string(), "cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json parse(const std::string& text, const std::string& origin) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw MotionDataError(origin, std::string("invalid JSON: ") + e.what());
  }
}

double finite_number(const json& v, const std::string& origin, const std::string& what) {
  if (!v.is_number()) throw MotionDataError(origin, what + " is not a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw MotionDataError(origin, what + " is not finite");
  return d;
}

double read_fps(const json& j, const std::string& origin) {
  if (!j.contains("fps")) throw MotionDataError(origin, "missing \"fps\"");
  const double fps = finite_number(j["fps"], origin, "fps");
  if (fps <= 0 || fps > 1000) throw MotionDataError(origin, "fps out of range (0, 1000]");
  return fps;
}

std::string optional_string(const json& j, const char* key) {
  return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
}

double round4(double v) { return std::round(v * 1e4) / 1e4; }

}  // namespace

void write_motion_clip(const fs::path& file, const MotionClip& clip) {
  json j{{"format", "startle.motion_clip"}, {"version", 1}, {"id", clip.id}, {"fps", clip.fps},
         {"fear_class", clip.fear_class}, {"subject", clip.subject}, {"source", clip.source},
         {"landmarks", kLandmarkIds}};
  json frames = json::array();
  for (const auto& f : clip.frames) {
    json row = json::array();
    for (const auto* p : points(f))
      for (int k = 0; k < 3; ++k) row.push_back(round4((*p)(k)));  // 0.1 mm: far below MediaPipe noise
    frames.push_back(std::move(row));
  }
  j["frames"] = std::move(frames);
  std::ofstream out(file);
  if (!out) throw MotionDataError(file.string(), "cannot write");
  out << j.dump() << "\n";
  if (!out) throw MotionDataError(file.string(), "write failed");
}

MotionClip parse_motion_clip(const std::string& text, const std::string& origin) {
  const json j = parse(text, origin);
  if (!j.is_object() || j.value("format", "") != "startle.motion_clip")
    throw MotionDataError(origin, "not a startle.motion_clip file");
  if (j.value("version", 0) != 1) throw MotionDataError(origin, "unsupported version");
  MotionClip clip;
  clip.fps = read_fps(j, origin);
  clip.id = optional_string(j, "id");
  clip.fear_class = optional_string(j, "fear_class");
  clip.subject = optional_string(j, "subject");
  clip.source = optional_string(j, "source");
  if (!j.contains("frames") || !j["frames"].is_array()) throw MotionDataError(origin, "missing \"frames\" array");
  const auto& frames = j["frames"];
  if (frames.size() > kMaxFrames) throw MotionDataError(origin, "too many frames");
  clip.frames.reserve(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto& row = frames[i];
    if (!row.is_array() || row.size() != 18)
      throw MotionDataError(origin, "frame " + std::to_string(i) + " does not hold 18 numbers");
    HumanArmFrame f;
    auto p = points(f);
    for (int k = 0; k < 18; ++k) (*p[k / 3])(k % 3) = finite_number(row[k], origin, "frame " + std::to_string(i));
    clip.frames.push_back(f);
  }
  if (clip.frames.empty()) throw MotionDataError(origin, "no frames");
  return clip;
}

MotionClip read_motion_clip(const fs::path& file) {
  MotionClip clip = parse_motion_clip(read_text(file), file.string());
  if (clip.id.empty()) clip.id = file.stem().string();
  return clip;
}

std::vector<MotionClip> read_motion_dir(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw MotionDataError(dir.string(), "not a directory");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw MotionDataError(dir.string(), "no *.json motion clips");
  std::vector<MotionClip> clips;
  for (const auto& f : files) clips.push_back(read_motion_clip(f));
  return clips;
}

MotionClip import_mediapipe_pose(const fs::path& file, const MediaPipeImportOptions& options) {
  MotionClip clip = import_mediapipe_pose_json(parse(read_text(file), file.string()), file.string(), options);
  clip.source = "mediapipe:" + file.filename().string();
  clip.id = file.stem().string();
  return clip;
}

MotionClip import_mediapipe_pose_json(const json& j, const std::string& origin, const MediaPipeImportOptions& options) {
  if (!j.is_object() || !j.contains("frames") || !j["frames"].is_array())
    throw MotionDataError(origin, "expected {\"fps\": …, \"frames\": [...]}");
  MotionClip clip;
  clip.fps = read_fps(j, origin);
  clip.fear_class = options.fear_class;
  clip.subject = options.subject;
  const auto& frames = j["frames"];
  if (frames.empty() || frames.size() > kMaxFrames) throw MotionDataError(origin, "frame count out of range");
  const std::size_t n = frames.size();
  // values[landmark][frame], valid[landmark][frame]
  std::vector<std::vector<Eigen::Vector3d>> values(6, std::vector<Eigen::Vector3d>(n, Eigen::Vector3d::Zero()));
  std::vector<std::vector<bool>> valid(6, std::vector<bool>(n, false));
  for (std::size_t i = 0; i < n; ++i) {
    const json* lm = &frames[i];
    if (lm->is_object()) {
      if (lm->contains("pose_world_landmarks")) lm = &(*lm)["pose_world_landmarks"];
      else if (lm->contains("landmarks")) lm = &(*lm)["landmarks"];
      else continue;
    }
    if (lm->is_null() || (lm->is_array() && lm->empty())) continue;
    if (!lm->is_array() || lm->size() != 33)
      throw MotionDataError(origin, "frame " + std::to_string(i) + ": expected 33 pose landmarks");
    for (int k = 0; k < 6; ++k) {
      const json& p = (*lm)[kLandmarkIds[k]];
      const std::string what = "frame " + std::to_string(i) + " landmark " + std::to_string(kLandmarkIds[k]);
      double x, y, z, vis = 1.0;
      if (p.is_object()) {
        if (!p.contains("x") || !p.contains("y") || !p.contains("z")) throw MotionDataError(origin, what + ": needs x, y, z");
        x = finite_number(p["x"], origin, what);
        y = finite_number(p["y"], origin, what);
        z = finite_number(p["z"], origin, what);
        if (p.contains("visibility")) vis = finite_number(p["visibility"], origin, what);
      } else if (p.is_array() && (p.size() == 3 || p.size() == 4)) {
        x = finite_number(p[0], origin, what);
        y = finite_number(p[1], origin, what);
        z = finite_number(p[2], origin, what);
        if (p.size() == 4) vis = finite_number(p[3], origin, what);
      } else {
        throw MotionDataError(origin, what + ": expected {x,y,z,visibility} or [x,y,z,visibility]");
      }
      if (vis < options.min_visibility) continue;
      values[k][i] = {x, y, z};
      valid[k][i] = true;
    }
  }
  for (int k = 0; k < 6; ++k) {
    std::vector<std::size_t> good;
    for (std::size_t i = 0; i < n; ++i)
      if (valid[k][i]) good.push_back(i);
    if (good.empty())
      throw MotionDataError(origin, "landmark " + std::to_string(kLandmarkIds[k]) + " is never visible");
    for (std::size_t i = 0; i < n; ++i) {
      if (valid[k][i]) continue;
      auto hi = std::lower_bound(good.begin(), good.end(), i);
      if (hi == good.begin()) values[k][i] = values[k][*hi];
      else if (hi == good.end()) values[k][i] = values[k][good.back()];
      else {
        const std::size_t a = *(hi - 1), b = *hi;
        const double w = double(i - a) / double(b - a);
        values[k][i] = (1 - w) * values[k][a] + w * values[k][b];
      }
    }
  }
  clip.frames.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto p = points(clip.frames[i]);
    for (int k = 0; k < 6; ++k) *p[k] = values[k][i];
  }
  return clip;
}

MotionClip resample_clip(const MotionClip& clip, double fps) {
  if (!(fps > 0) || fps > 1000) throw std::invalid_argument("resample_clip: fps out of range");
  MotionClip out = clip;
  out.fps = fps;
  if (clip.frames.size() < 2 || std::abs(fps - clip.fps) < 1e-9) return out;
  const double duration = clip.duration_s();
  const std::size_t n = static_cast<std::size_t>(std::floor(duration * fps + 1e-9)) + 1;
  out.frames.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double src = std::min(i / fps * clip.fps, double(clip.frames.size() - 1));
    const std::size_t a = static_cast<std::size_t>(std::floor(src));
    const std::size_t b = std::min(a + 1, clip.frames.size() - 1);
    const double w = src - a;
    auto pa = points(clip.frames[a]);
    auto pb = points(clip.frames[b]);
    auto po = points(out.frames[i]);
    for (int k = 0; k < 6; ++k) *po[k] = (1 - w) * *pa[k] + w * *pb[k];
  }
  return out;
}

}  // namespace startle::motion
