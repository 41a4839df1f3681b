#include "server/api/armed_memory.hpp"

#include <spdlog/spdlog.h>

#include <fstream>

namespace startle::server {
namespace fs = std::filesystem;

ArmedMemory::ArmedMemory(fs::path file) : file_(std::move(file)) {
  std::error_code ec;
  disarmed_by_restart_ = fs::exists(file_, ec);
  if (disarmed_by_restart_) spdlog::warn("the robot was armed before this server started; it starts disarmed");
}

void ArmedMemory::set(bool armed) {
  disarmed_by_restart_ = false;
  std::error_code ec;
  if (armed) {
    fs::create_directories(file_.parent_path(), ec);
    std::ofstream(file_) << "armed\n";
  } else {
    fs::remove(file_, ec);
  }
}

}  // namespace startle::server
