#include "server/motion/demonstration_store.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <random>

#include "core/store/store.hpp"
#include "core/util/utc_time.hpp"

namespace startle::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string utc_stamp() { return utc_now(kUtcCompact); }

std::string random_hex(int digits) {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (int i = 0; i < digits; ++i) s += hex[rng() % 16];
  return s;
}

}  // namespace

DemonstrationStore::DemonstrationStore(fs::path dir) : dir_(std::move(dir)) { fs::create_directories(dir_); }

fs::path DemonstrationStore::file_of(const std::string& id) const { return dir_ / (id + ".json"); }

std::string DemonstrationStore::add(motion::MotionClip clip) {
  std::lock_guard lock(mutex_);
  std::string id;
  do id = clip.subject + "-" + clip.fear_class + "-" + utc_stamp() + "-" + random_hex(6);
  while (fs::exists(file_of(id)));
  clip.id = id;
  // Written under a temporary name first: a listing never sees half a file.
  const fs::path tmp = dir_ / (id + ".json.part");
  motion::write_motion_clip(tmp, clip);
  fs::rename(tmp, file_of(id));
  return id;
}

std::vector<motion::MotionClip> DemonstrationStore::read_all() const {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir_))
    if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<motion::MotionClip> clips;
  for (const auto& f : files) {
    try {
      clips.push_back(motion::read_motion_clip(f));
    } catch (const motion::MotionDataError& e) {
      spdlog::warn("motion demonstrations: skipping {}", e.what());
    }
  }
  return clips;
}

json DemonstrationStore::summary(const motion::MotionClip& c) {
  return {{"id", c.id}, {"fear_class", c.fear_class}, {"subject", c.subject}, {"fps", c.fps},
          {"frames", c.frames.size()}, {"duration_s", c.duration_s()}, {"source", c.source}};
}

json DemonstrationStore::list(const std::string& fear_class) const {
  std::lock_guard lock(mutex_);
  json out = json::array();
  for (const auto& c : read_all())
    if (fear_class.empty() || c.fear_class == fear_class) out.push_back(summary(c));
  return out;
}

std::optional<motion::MotionClip> DemonstrationStore::get(const std::string& id) const {
  if (!store::is_safe_name(id)) return std::nullopt;
  std::lock_guard lock(mutex_);
  if (!fs::is_regular_file(file_of(id))) return std::nullopt;
  return motion::read_motion_clip(file_of(id));
}

bool DemonstrationStore::remove(const std::string& id) {
  if (!store::is_safe_name(id)) return false;
  std::lock_guard lock(mutex_);
  return fs::remove(file_of(id));
}

std::vector<motion::MotionClip> DemonstrationStore::of_class(const std::string& fear_class) const {
  std::lock_guard lock(mutex_);
  auto all = read_all();
  std::vector<motion::MotionClip> out;
  std::copy_if(all.begin(), all.end(), std::back_inserter(out), [&](const auto& c) { return c.fear_class == fear_class; });
  return out;
}

}  // namespace startle::server
