// Whether the robot was armed when the server last ran. Every server starts disarmed (a restart
// must never leave a robot reacting to sounds unnoticed); if it was armed before, /api/state
// says "disarmed_by_restart" until an operator arms or disarms. <data_dir>/armed exists while
// an operator has it armed.
#pragma once
#include <atomic>
#include <filesystem>

namespace startle::server {

class ArmedMemory {
 public:
  explicit ArmedMemory(std::filesystem::path file);
  void set(bool armed);  // an operator armed / disarmed (or E-STOP): the notice is over
  bool disarmed_by_restart() const { return disarmed_by_restart_.load(); }

 private:
  std::filesystem::path file_;
  std::atomic<bool> disarmed_by_restart_{false};
};

}  // namespace startle::server
