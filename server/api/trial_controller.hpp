// What the REST and /ws control layer asks of the fear module. The server owns no trial logic:
// `startle serve` wires an implementation backed by the real FearModule; tests use their own.
// Calls return quickly — a trial runs asynchronously and reports through the EventBus.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

namespace startle::server {

// A refused control request; `status` is the HTTP status it maps to.
class ControlError : public std::runtime_error {
 public:
  enum class Kind { invalid, busy, unavailable };
  ControlError(Kind kind, const std::string& message) : std::runtime_error(message), kind(kind) {}
  Kind kind;
};

struct RunOptions {
  std::optional<std::uint64_t> seed;
};

struct TriggerRequest {
  std::string sound_bytes;  // an uploaded WAV/FLAC/OGG file's bytes
  std::string sound_name;   // its file name (for the record)
  double azimuth_deg = 0;
  double elevation_deg = 0;
  // The scene to look at: a scenario file whose scene is used; empty = the robot's current view.
  std::filesystem::path scene_scenario;
  RunOptions options;
};

struct FearClassMode {
  std::string mode = "random";  // random | fixed | per_sound
  std::string fixed_class;      // for "fixed"
  std::map<std::string, std::string> per_sound;  // sound class → fear class, for "per_sound"
};

class TrialController {
 public:
  virtual ~TrialController() = default;

  // {"state": "idle"|"armed"|"triggered"|…, "armed": bool, "trial": id|null, "fear_class_mode": {…},
  //  "sensitivity": x, …} — whatever the module reports, as JSON.
  virtual nlohmann::json state() const = 0;
  virtual std::vector<std::string> fear_classes() const = 0;
  // The loaded sound classifier's classes and the scene objects the loaded detector can report
  // (its class map's targets); empty: not known here (the server then reads them from the config).
  virtual std::vector<std::string> sound_classes() const { return {}; }
  virtual std::vector<std::string> detector_objects() const { return {}; }

  // Starts a trial from a scenario file (paths inside it resolve against its folder); returns
  // the trial id. Throws ControlError (busy while a trial runs, invalid for a bad scenario).
  virtual std::string run_scenario(const std::filesystem::path& scenario_file, const RunOptions& options) = 0;
  virtual std::string trigger(const TriggerRequest& request) = 0;

  virtual void arm() = 0;
  virtual void disarm() = 0;
  virtual void stop(const std::string& reason) = 0;  // aborts the running trial, if any
  virtual void estop() = 0;                          // stops all motion now, aborts, disarms
  virtual void set_fear_class_mode(const FearClassMode& mode) = 0;
  virtual void set_sensitivity(double value) = 0;  // 0..1

  // Starts publishing the robot's current camera view (live "frame" events, view -1) while
  // `wanted()` is true, e.g. while a /ws client subscribes to frames. No-op where there is none.
  virtual void start_live_feed(std::function<bool()> wanted) { (void)wanted; }

  // Graceful shutdown: abort any running trial and stop producing events.
  virtual void shutdown() = 0;
};

}  // namespace startle::server
