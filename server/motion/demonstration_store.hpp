// The recorded demonstrations: one motion clip file (models/motion/motion_clip.hpp format) per
// demonstration in <data_dir>/motion/demonstrations, listed, read and deleted by id.
#pragma once
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "models/motion/motion_clip.hpp"

namespace startle::server {

class DemonstrationStore {
 public:
  explicit DemonstrationStore(std::filesystem::path dir);

  // Gives the clip a new id ("<subject>-<class>-<UTC time>-<random>"), writes it, returns the id.
  std::string add(motion::MotionClip clip);
  // Summaries (no frames), newest id last; fear_class empty = all.
  nlohmann::json list(const std::string& fear_class = "") const;
  std::optional<motion::MotionClip> get(const std::string& id) const;
  bool remove(const std::string& id);
  std::vector<motion::MotionClip> of_class(const std::string& fear_class) const;
  const std::filesystem::path& dir() const { return dir_; }

  static nlohmann::json summary(const motion::MotionClip& clip);

 private:
  std::filesystem::path file_of(const std::string& id) const;
  std::vector<motion::MotionClip> read_all() const;
  std::filesystem::path dir_;
  mutable std::mutex mutex_;
};

}  // namespace startle::server
