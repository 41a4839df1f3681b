#include "tests/fuzz/fuzz_server.hpp"

#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <latch>
#include <memory>
#include <mutex>

#include "core/audio/audio_error.hpp"
#include "core/audio/audio_io.hpp"
#include "core/config/config_error.hpp"
#include "core/config/config_loader.hpp"
#include "core/pipeline/event_bus.hpp"
#include "core/pipeline/scenario.hpp"
#include "server/api/trial_controller.hpp"
#include "server/app/server_app.hpp"
#include "server/motion/motion_routes.hpp"
#include "server/video/video_routes.hpp"

namespace startle::server {
// The motion and video routes need the learned models and OpenCV/ffmpeg, which these targets
// do not build; ServerApp's other wiring is used as it is.
// Without the video worker no study video resolves to a file: studies naming a trial or a
// survey video are refused with 422, as on a server whose videos are off.
study::StudyVideoResolver add_video_routes(Router&, ApiContext&, pipeline::EventBus&, const config::Config&) { return {}; }
void add_motion_routes(Router&, ApiContext&, const config::Config&) {}
}  // namespace startle::server

namespace startle::fuzz {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using server::ControlError;
using Kind = ControlError::Kind;

// Handles what REST and /ws hand to the trial controller as FearTrialController does before a
// trial starts (the sound is decoded, scenario files are loaded and validated, with the same
// mapping of errors to ControlError), then returns a trial id without running anything.
class FuzzController : public server::TrialController {
 public:
  json state() const override {
    std::lock_guard lock(mutex_);
    return {{"state", armed_ ? "armed" : "idle"}, {"armed", armed_}, {"trial", nullptr},
            {"fear_class_mode", mode_.mode}, {"fixed_class", mode_.fixed_class}, {"per_sound", mode_.per_sound},
            {"sensitivity", sensitivity_}};
  }
  std::vector<std::string> fear_classes() const override { return {"protect_head", "step_back", "cover_face"}; }

  std::string run_scenario(const fs::path& file, const server::RunOptions&) override {
    return guarded([&] {
      const auto s = pipeline::load_scenario(file);
      return next_id();
    });
  }
  std::string trigger(const server::TriggerRequest& r) override {
    return guarded([&] {
      const auto clip = audio::decode_upload(r.sound_bytes, upload_limits_);
      if (!r.scene_scenario.empty()) pipeline::load_scenario(r.scene_scenario);
      return next_id();
    });
  }
  void arm() override { set([&] { armed_ = true; }); }
  void disarm() override { set([&] { armed_ = false; }); }
  void stop(const std::string&) override {}
  void estop() override { set([&] { armed_ = false; }); }
  void set_fear_class_mode(const server::FearClassMode& m) override { set([&] { mode_ = m; }); }
  void set_sensitivity(double v) override { set([&] { sensitivity_ = v; }); }
  void shutdown() override {}

 private:
  template <class F>
  static auto guarded(F&& f) -> decltype(f()) {  // FearTrialController::guarded's mapping
    try {
      return f();
    } catch (const ControlError&) {
      throw;
    } catch (const std::invalid_argument& e) {
      throw ControlError(Kind::invalid, e.what());
    } catch (const config::ConfigError& e) {
      throw ControlError(Kind::invalid, e.what());
    } catch (const audio::AudioError& e) {
      throw ControlError(Kind::invalid, e.what());
    } catch (const std::logic_error& e) {
      throw ControlError(Kind::invalid, e.what());
    }
  }
  template <class F>
  void set(F&& f) {
    std::lock_guard lock(mutex_);
    f();
  }
  std::string next_id() { return "trial-run-" + std::to_string(++trials_); }

  audio::UploadLimits upload_limits_;  // the defaults, as server.max_upload_audio_s' default
  mutable std::mutex mutex_;
  bool armed_ = false;
  double sensitivity_ = 0.5;
  server::FearClassMode mode_;
  std::atomic<int> trials_{0};
};

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// A valid 16-bit mono WAV of `frames` samples (a stored trial's clip).
// I/O threads of the fuzzed server: 2 as in production by default (STARTLE_FUZZ_THREADS).
int server_threads() {
  const char* v = std::getenv("STARTLE_FUZZ_THREADS");
  return v && *v ? std::max(1, std::atoi(v)) : 2;
}

std::string tiny_wav(int frames) {
  audio::AudioClip clip;
  clip.sample_rate = 16000;
  clip.channels.assign(1, std::vector<float>(static_cast<std::size_t>(frames)));
  for (int i = 0; i < frames; ++i) clip.channels[0][static_cast<std::size_t>(i)] = (i % 16 < 8) ? 0.25f : -0.25f;
  return audio::encode_wav(clip);
}

}  // namespace

struct FuzzServer::Impl {
  fs::path dir;
  std::unique_ptr<pipeline::EventBus> bus;
  std::unique_ptr<FuzzController> controller;
  std::unique_ptr<server::ServerApp> app;
  std::size_t inputs = 0;
  std::size_t reset_every = 20000;
  int generation = 0;
};

FuzzServer::FuzzServer() : impl_(new Impl) {
  ::signal(SIGPIPE, SIG_IGN);  // a client write after the server closed must not kill us
  ::unsetenv("STARTLE_TOKEN");  // the token below is the one the seeds carry
  ::setenv("STARTLE_HOME", STARTLE_SOURCE_DIR, 1);
  server_errors_are_findings();
  if (const char* v = std::getenv("STARTLE_FUZZ_RESET_EVERY")) impl_->reset_every = std::strtoul(v, nullptr, 10);
  start();
}

FuzzServer& FuzzServer::get() {
  static FuzzServer* server = new FuzzServer();  // never destroyed: libFuzzer exits with _exit
  return *server;
}

unsigned short FuzzServer::port() const { return impl_->app->port(); }

void FuzzServer::start() {
  auto& m = *impl_;
  m.dir = scratch_dir() / ("server-" + std::to_string(m.generation++));
  const fs::path data = m.dir / "data", web = m.dir / "web";
  write_file(web / "index.html", "<!doctype html><title>startle fuzz</title>");
  write_file(web / "app.js", "console.log('startle');\n");
  write_file(web / "sub" / "index.html", "<p>sub</p>");
  write_file(m.dir / "secret.txt", kSecret);
  write_file(data / "secret.txt", kSecret);
  const json doc = {
      {"server",
       {{"port", 0},
        {"threads", server_threads()},
        {"data_dir", data.string()},
        {"web_root", web.string()},
        {"operator_token", kToken},
        {"public_read", true},
        {"request_timeout_s", 20},
        {"ws", {{"ping_interval_ms", 500}}}}},
      {"store", {{"synchronous", "normal"}}},
      {"log", {{"level", "off"}}}};
  const auto cfg = config::validate_config(doc, "fuzz config", m.dir);
  m.bus = std::make_unique<pipeline::EventBus>();
  m.controller = std::make_unique<FuzzController>();
  server::ServerAppOptions o;
  o.port = 0;
  o.scenarios_dir = fs::path(STARTLE_SOURCE_DIR) / "config" / "scenarios";
  m.app = std::make_unique<server::ServerApp>(cfg, *m.bus, m.controller.get(), o);
  m.app->start();

  // Something for the session, trial and media routes to find.
  auto& store = m.app->store();
  const auto session = store.create_session("p01", "expert", "fuzz", json{{"room", "lab"}});
  store.begin_trial(kTrialId, session.id, "dog_bark", 1.7e9, json{{"seed", 1}});
  store.record_event(kTrialId, 1, "trial_started", 0.0, json{{"scenario", "dog_bark"}});
  store.update_trial(kTrialId, json{{"verdict", "dog"}, {"sentence", "I think the dog barked."}});
  store.add_media(kTrialId, "clip.wav", "clip", "audio/wav", tiny_wav(4000));
  store.finish_trial(kTrialId, "done", "", 1.7e9 + 3);
}

void FuzzServer::stop() {
  auto& m = *impl_;
  m.app->stop();
  m.app.reset();
  m.controller.reset();
  m.bus.reset();
  std::error_code ec;
  fs::remove_all(m.dir, ec);
}

void FuzzServer::quiesce() {
  static const bool on = [] {
    const char* v = std::getenv("STARTLE_FUZZ_QUIESCE");
    return !(v && std::string(v) == "0");
  }();
  if (!on) return;
  const int n = server_threads();
  std::latch all_here(n), done(n);
  for (int i = 0; i < n; ++i)
    boost::asio::post(impl_->app->io(), [&] {
      all_here.arrive_and_wait();
      done.count_down();
    });
  done.wait();
}

bool FuzzServer::reset_due() const {
  return impl_->reset_every > 0 && (impl_->inputs + 1) % impl_->reset_every == 0;
}

void FuzzServer::next_input() {
  const bool reset = reset_due();
  ++impl_->inputs;
  if (reset) {
    stop();
    start();
  }
}

}  // namespace startle::fuzz
