// `startle bench stream`: 640×480 JPEG frames at --fps to --clients WebSocket clients over
// loopback, served by a real ServerApp in a child process (so its memory is measured alone).
// Phase 1: all clients read; phase 2: --stalled more clients connect and stop reading. Prints
// delivered fps per client (median), p95 frame latency (publish → client decode), the phase-2 /
// phase-1 fps ratio of the reading clients, and the server's peak RSS.
// --source live (default) streams what the dashboard's live panel gets: SimRobot's rendered view
// of a room with a real photo in it, JPEG-encoded by the product's LiveCamera, while the head
// sweeps; --source synthetic streams pre-encoded frames, which measures the server alone.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <fstream>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "core/config/config_loader.hpp"
#include "core/pipeline/event_bus.hpp"
#include "core/pipeline/live_camera.hpp"
#include "core/robot/sim_robot.hpp"
#include "server/app/server_app.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/json_output.hpp"
#include "server/ws/frame_header.hpp"

namespace {
namespace beast = boost::beast;
namespace asio = boost::asio;
namespace websocket = beast::websocket;
using nlohmann::json;

struct Options {
  int clients = 20;
  int fps = 30;
  double seconds = 10;
  int stalled = 1;
  int width = 640, height = 480;
  std::string source = "live";  // live | synthetic
  bool json = false;
};

double mono_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double peak_rss_mb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

// Camera-like frames: a textured room with a moving object, so JPEGs have a realistic size.
std::vector<std::shared_ptr<const std::vector<std::uint8_t>>> make_frames(int w, int h, int n) {
  std::vector<std::shared_ptr<const std::vector<std::uint8_t>>> out;
  cv::Mat base(h, w, CV_8UC3);
  cv::RNG rng(12345);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      base.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(90 + y / 8), static_cast<uchar>(110 + x / 10),
                                           static_cast<uchar>(130 + ((x / 40 + y / 40) % 2) * 30));
  cv::Mat noise(h, w, CV_8UC3);
  rng.fill(noise, cv::RNG::NORMAL, 0, 12);
  base += noise;
  for (int i = 0; i < n; ++i) {
    cv::Mat img = base.clone();
    const int cx = w / 4 + (w / 2) * i / std::max(1, n - 1);
    cv::rectangle(img, {cx - 60, h / 2 - 80}, {cx + 60, h / 2 + 80}, cv::Scalar(30, 60, 160), -1);
    cv::circle(img, {cx, h / 2 - 110}, 35, cv::Scalar(60, 90, 200), -1);
    cv::putText(img, "frame " + std::to_string(i), {20, 40}, cv::FONT_HERSHEY_SIMPLEX, 1.0, cv::Scalar(255, 255, 255), 2);
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, 80});
    out.push_back(std::make_shared<const std::vector<std::uint8_t>>(std::move(jpeg)));
  }
  return out;
}

// The product's live feed: LiveCamera on a SimRobot whose head sweeps ±40° (so every frame is a
// new rendering), until the parent closes `control_fd`.
// `clock_fd` gets the offset from the frames' timestamps (the robot's clock) to CLOCK_MONOTONIC,
// which the parent's latency measurement uses.
void publish_live_until_closed(const Options& o, startle::pipeline::EventBus& bus, int control_fd, int clock_fd) {
  namespace robot = startle::robot;
  robot::SimRobotParams rp;
  rp.speech_blocks = false;
  robot::SceneCameraSpec scene;
  scene.camera.width = o.width;
  scene.camera.height = o.height;
  const std::filesystem::path photo = "/usr/share/darknet/data/dog.jpg";  // Debian's darknet
  if (std::filesystem::exists(photo)) scene.objects.push_back({"dog", photo, {0, 0, 1, 1}, 0, 2, 0.6, 0});
  auto sim = std::make_shared<robot::SimRobot>(rp, scene, [](const std::vector<float>& mono, int sr, const robot::SoundPlacement&) {
    startle::audio::AudioClip c;  // no sounds in this bench
    c.sample_rate = sr;
    c.channels.assign(4, mono);
    return c;
  });
  const double offset = mono_now() - sim->now_s();
  if (::write(clock_fd, &offset, sizeof offset) != sizeof offset) throw std::runtime_error("pipe");
  startle::pipeline::LiveCamera live(sim, bus, o.fps, [] { return true; });
  for (int i = 0;; ++i) {
    char c;
    if (::read(control_fd, &c, 1) == 0) break;
    sim->turn({(i % 2 ? 40.0 : -40.0) * M_PI / 180.0, 0, 0});
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  live.stop();
}

// Pre-encoded frames at `fps` until the parent closes `control_fd`.
void publish_synthetic_until_closed(const Options& o, startle::pipeline::EventBus& bus, int control_fd, int clock_fd) {
  const auto frames = make_frames(o.width, o.height, 30);
  const double offset = 0;  // stamped with mono_now() itself
  if (::write(clock_fd, &offset, sizeof offset) != sizeof offset) throw std::runtime_error("pipe");
  const auto period = std::chrono::duration<double>(1.0 / o.fps);
  auto next = std::chrono::steady_clock::now();
  for (std::uint64_t i = 0;; ++i) {
    char c;
    if (::read(control_fd, &c, 1) == 0) break;  // parent closed: stop
    startle::pipeline::payload::Frame f;
    f.live = true;
    auto e = startle::pipeline::make_event("", mono_now(), f);
    e.jpeg = frames[i % frames.size()];
    bus.publish(std::move(e));
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
}

// The child: a real server publishing live frames at `fps` until the parent closes `control`.
[[noreturn]] void run_server_child(const Options& o, int port_fd, int control_fd, int result_fd) {
  int code = 0;
  try {
    char tmpl[] = "/tmp/startle-bench-stream-XXXXXX";
    const char* dir = ::mkdtemp(tmpl);
    if (!dir) throw std::runtime_error("mkdtemp failed");
    json doc = {{"server", {{"port", 0}, {"data_dir", std::string(dir) + "/data"}, {"web_root", std::string(dir)}}},
                {"log", {{"level", "warn"}}}};
    auto cfg = startle::config::validate_config(doc, "bench", dir);
    startle::pipeline::EventBus bus;
    {
      startle::server::ServerApp app(cfg, bus, nullptr);
      app.start();
      const unsigned short port = app.port();
      if (::write(port_fd, &port, sizeof port) != sizeof port) throw std::runtime_error("pipe");
      ::fcntl(control_fd, F_SETFL, O_NONBLOCK);
      if (o.source == "live") publish_live_until_closed(o, bus, control_fd, port_fd);
      else publish_synthetic_until_closed(o, bus, control_fd, port_fd);
      app.stop();
    }
    const double rss = peak_rss_mb();
    if (::write(result_fd, &rss, sizeof rss) != sizeof rss) code = 1;
    std::filesystem::remove_all(dir);
  } catch (const std::exception& e) {
    std::cerr << "bench server: " << e.what() << "\n";
    code = 1;
  }
  ::_exit(code);
}

class BenchClient : public std::enable_shared_from_this<BenchClient> {
 public:
  BenchClient(asio::io_context& ioc, unsigned short port, bool reads, const std::atomic<int>& phase, double clock_offset)
      : ws_(ioc), reads_(reads), phase_(phase), clock_offset_(clock_offset) {
    ws_.next_layer().connect({asio::ip::make_address("127.0.0.1"), port});
    ws_.read_message_max(16 << 20);
    ws_.handshake("127.0.0.1:" + std::to_string(port), "/ws");
    ws_.write(asio::buffer(std::string(R"({"type":"subscribe","topics":["frames"]})")));
  }
  void start() {
    if (reads_) read();
  }
  void close() {
    beast::error_code ignored;
    ws_.next_layer().close(ignored);
  }
  std::array<std::uint64_t, 3> frames{};  // per phase (0: warm-up)
  std::vector<double> latencies_ms;       // phase 1 only

 private:
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return;
      if (self->ws_.got_binary()) {
        const auto msg = beast::buffers_to_string(self->buffer_.data());
        try {
          const auto d = startle::server::decode_frame(msg);
          const int p = self->phase_.load();
          if (p >= 0 && p < 3) ++self->frames[static_cast<std::size_t>(p)];
          if (p == 1) self->latencies_ms.push_back((mono_now() - (d.header.t + self->clock_offset_)) * 1000.0);
        } catch (const std::exception&) {
        }
      }
      self->buffer_.consume(self->buffer_.size());
      self->read();
    });
  }
  websocket::stream<asio::ip::tcp::socket> ws_;
  beast::flat_buffer buffer_;
  bool reads_;
  const std::atomic<int>& phase_;
  double clock_offset_;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto idx = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  return v[std::min(idx, v.size() - 1)];
}

int bench(const Options& o) {
  if (o.clients < 1 || o.clients > 500) throw startle::cli::UsageError("--clients must be in 1..500");
  if (o.fps < 1 || o.fps > 240) throw startle::cli::UsageError("--fps must be in 1..240");
  if (!(o.seconds >= 1 && o.seconds <= 600)) throw startle::cli::UsageError("--seconds must be in 1..600");
  if (o.stalled < 0 || o.stalled > 100) throw startle::cli::UsageError("--stalled must be in 0..100");
  if (o.source == "live" && o.fps > 60) throw startle::cli::UsageError("--fps must be in 1..60 with --source live");
  int port_pipe[2], control_pipe[2], result_pipe[2];
  if (::pipe(port_pipe) || ::pipe(control_pipe) || ::pipe(result_pipe)) throw std::runtime_error("pipe failed");
  std::cout.flush();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    ::close(port_pipe[0]);
    ::close(control_pipe[1]);
    ::close(result_pipe[0]);
    run_server_child(o, port_pipe[1], control_pipe[0], result_pipe[1]);
  }
  ::close(port_pipe[1]);
  ::close(control_pipe[0]);
  ::close(result_pipe[1]);
  unsigned short port = 0;
  if (::read(port_pipe[0], &port, sizeof port) != sizeof port) {
    ::waitpid(pid, nullptr, 0);
    throw std::runtime_error("the bench server did not start");
  }
  double clock_offset = 0;  // frame timestamp + offset = CLOCK_MONOTONIC
  if (::read(port_pipe[0], &clock_offset, sizeof clock_offset) != sizeof clock_offset) {
    ::waitpid(pid, nullptr, 0);
    throw std::runtime_error("the bench server did not start publishing");
  }

  asio::io_context ioc;
  std::atomic<int> phase{0};
  std::vector<std::shared_ptr<BenchClient>> readers, stalled;
  for (int i = 0; i < o.clients; ++i) readers.push_back(std::make_shared<BenchClient>(ioc, port, true, phase, clock_offset));
  for (auto& c : readers) c->start();
  auto guard = asio::make_work_guard(ioc);
  std::thread io([&] { ioc.run(); });
  auto sleep_s = [](double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); };
  sleep_s(1.0);  // warm-up: connections settle
  phase = 1;
  sleep_s(o.seconds);
  phase = 3;  // between phases: not counted
  if (o.stalled > 0) {
    asio::post(ioc, [&] {
      for (int i = 0; i < o.stalled; ++i) stalled.push_back(std::make_shared<BenchClient>(ioc, port, false, phase, clock_offset));
    });
    sleep_s(2.0);  // let the stalled clients' socket buffers fill up
    phase = 2;
    sleep_s(o.seconds);
  }
  phase = 3;
  ::close(control_pipe[1]);  // the server child stops publishing and reports its memory
  double rss = -1;
  if (::read(result_pipe[0], &rss, sizeof rss) != sizeof rss) rss = -1;
  int status = 0;
  ::waitpid(pid, &status, 0);
  asio::post(ioc, [&] {
    for (auto& c : readers) c->close();
    for (auto& c : stalled) c->close();
  });
  guard.reset();
  ioc.stop();
  io.join();

  std::vector<double> fps1, fps2, lat;
  for (const auto& c : readers) {
    fps1.push_back(static_cast<double>(c->frames[1]) / o.seconds);
    fps2.push_back(static_cast<double>(c->frames[2]) / o.seconds);
    lat.insert(lat.end(), c->latencies_ms.begin(), c->latencies_ms.end());
  }
  const double m1 = median(fps1);
  json result = {{"source", o.source},
                 {"fps_per_client_median", m1},
                 {"p95_latency_ms", percentile(lat, 0.95)},
                 {"fps_ratio_with_stalled", o.stalled > 0 && m1 > 0 ? json(median(fps2) / m1) : json(nullptr)},
                 {"server_rss_mb_max", rss}};
  if (!o.json) {
    std::cout << "clients " << o.clients << " (+" << o.stalled << " stalled), " << o.fps << " fps offered, "
              << o.width << "x" << o.height << " JPEG (" << o.source << "), " << o.seconds << " s per phase\n";
  }
  startle::cli::print_result(result, o.json);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : 1;
}

startle::cli::CommandRegistration registration{{"bench", "stream", "Benchmark WebSocket frame streaming", [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("--clients", o->clients, "reading WebSocket clients");
  app.add_option("--fps", o->fps, "frames per second published");
  app.add_option("--seconds", o->seconds, "seconds per phase");
  app.add_option("--stalled", o->stalled, "clients that stop reading in phase 2");
  app.add_option("--width", o->width, "frame width")->check(CLI::Range(16, 4096));
  app.add_option("--height", o->height, "frame height")->check(CLI::Range(16, 4096));
  app.add_option("--source", o->source, "live: SimRobot's rendered view through LiveCamera; synthetic: pre-encoded frames")
      ->check(CLI::IsMember({"live", "synthetic"}));
  startle::cli::add_json_flag(app, o->json);
  return [o] { return bench(*o); };
}}};

}  // namespace
