// `startle bench soak`: the real `startle serve` (a child process: this same executable, the same
// config loader with --config/--set, the fear module on the simulated robot, a scratch data dir)
// under a long, realistic load: --clients WebSocket clients subscribed to the trial and state
// topics, /api/health polled continuously, and a scenario run over REST every --trial-every-s.
// Every trial is checked: each client must have received every event the store has for it (by
// seq), in order. The server's RSS is sampled from /proc/<pid>/status every second.
//
// Why a child process and not an in-process ServerApp: the RSS measured is the server's alone
// (not the clients', the bench's buffers or its allocator arenas), the code path is exactly
// `serve`'s (saved config, signal handling, graceful shutdown and its exit code), and a crash
// of the server is seen as a crash instead of taking the bench down with it.
//
// Prints {errors, missed_events, rss_mb_start, rss_mb_end, health_p95_ms, rss_mb_by_minute, ...};
// exit code 1 when there were errors or missed events.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "core/config/config_loader.hpp"
#include "server/cli/command_registry.hpp"
#include "server/cli/config_options.hpp"
#include "server/cli/json_output.hpp"

namespace {
namespace beast = boost::beast;
namespace asio = boost::asio;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Options {
  int clients = 100;
  double minutes = 10;
  double trial_every_s = 10;
  int health_interval_ms = 200;
  double warmup_s = 60;
  std::string scenario;  // empty: cycle through every scenario the server lists
  bool frames = false;   // also subscribe to the frames topic (binary JPEGs)
  bool keep_data = false;
  std::vector<std::string> server_env;  // KEY=VALUE for the server only (e.g. a profiler's LD_PRELOAD)
  std::string config;
  std::vector<std::string> overrides;
  bool json = false;
};

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  const auto idx = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  return v[std::min(idx, v.size() - 1)];
}

double round2(double x) { return std::round(x * 100.0) / 100.0; }

// ------------------------------------------------------------------ the server child

struct ProcMemory {
  double rss_mb = -1, anon_mb = -1, file_mb = -1, hwm_mb = -1;
};

ProcMemory read_memory(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  ProcMemory m;
  std::string line;
  auto kb = [](const std::string& l) { return std::stod(l.substr(l.find(':') + 1)) / 1024.0; };
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) m.rss_mb = kb(line);
    else if (line.rfind("RssAnon:", 0) == 0) m.anon_mb = kb(line);
    else if (line.rfind("RssFile:", 0) == 0) m.file_mb = kb(line);
    else if (line.rfind("VmHWM:", 0) == 0) m.hwm_mb = kb(line);
  }
  return m;
}

class ServerChild {
 public:
  ServerChild(const Options& o, const fs::path& dir, const std::string& token) : err_file_(dir / "serve.err") {
    const fs::path self = fs::read_symlink("/proc/self/exe");
    std::vector<std::string> args = {self.string(), "serve", "--port", "0"};
    if (!o.config.empty()) args.insert(args.end(), {"--config", o.config});
    // Scratch locations first, so that the caller's --set can still override them.
    for (const std::string& s :
         {"server.data_dir=" + (dir / "data").string(), "server.web_root=" + (dir / "web").string(),
          "sim.speech_dir=" + (dir / "speech").string(), "pipeline.clip_dir=" + (dir / "clips").string(),
          std::string("log.level=warn")})
      args.insert(args.end(), {"--set", s});
    for (const auto& s : o.overrides) args.insert(args.end(), {"--set", s});
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe failed");
    std::cout.flush();
    std::cerr.flush();
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the bench
      ::dup2(out[1], 1);
      const int err = ::open(err_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (err >= 0) ::dup2(err, 2);
      ::close(out[0]);
      ::close(out[1]);
      ::setenv("STARTLE_TOKEN", token.c_str(), 1);
      for (const auto& kv : o.server_env) {
        const auto eq = kv.find('=');
        if (eq != std::string::npos) ::setenv(kv.substr(0, eq).c_str(), kv.substr(eq + 1).c_str(), 1);
      }
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(out[1]);
    out_fd_ = out[0];
    // Wait for "listening on http://HOST:PORT" (loading the models takes a while under ASan).
    const std::regex re(R"(listening on http://([0-9.]+):([0-9]+))");
    std::string text;
    const auto deadline = Clock::now() + std::chrono::minutes(5);
    char buf[4096];
    while (Clock::now() < deadline) {
      const auto n = ::read(out_fd_, buf, sizeof buf);
      if (n <= 0) break;
      text.append(buf, static_cast<std::size_t>(n));
      std::smatch m;
      if (std::regex_search(text, m, re)) {
        host_ = m[1];
        port_ = static_cast<unsigned short>(std::stoi(m[2]));
        break;
      }
    }
    if (port_ == 0) {
      stop(SIGKILL);
      throw std::runtime_error("startle serve did not start: " + tail_of_stderr());
    }
    // Keep draining its stdout so that it never blocks on a full pipe.
    drain_ = std::thread([fd = out_fd_] {
      char b[4096];
      while (::read(fd, b, sizeof b) > 0) {
      }
    });
  }
  ~ServerChild() {
    stop(SIGKILL);
    if (drain_.joinable()) drain_.join();
    if (out_fd_ >= 0) ::close(out_fd_);
  }

  pid_t pid() const { return pid_; }
  const std::string& host() const { return host_; }
  unsigned short port() const { return port_; }

  bool alive() {
    if (pid_ <= 0) return false;
    int status = 0;
    const auto r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      pid_ = -1;
      return false;
    }
    return true;
  }

  // Sends `sig`, waits up to 60 s (SIGKILL after that); returns the exit code (128+signal).
  int stop(int sig) {
    if (pid_ <= 0) return exit_code_;
    ::kill(pid_, sig);
    int status = 0;
    const auto deadline = Clock::now() + std::chrono::seconds(60);
    while (::waitpid(pid_, &status, WNOHANG) != pid_) {
      if (Clock::now() > deadline) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    pid_ = -1;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return exit_code_;
  }

  std::string tail_of_stderr(std::size_t max = 2000) const {
    std::ifstream in(err_file_);
    std::stringstream ss;
    ss << in.rdbuf();
    auto s = ss.str();
    return s.size() > max ? s.substr(s.size() - max) : s;
  }

 private:
  fs::path err_file_;
  pid_t pid_ = -1;
  int exit_code_ = -1;
  int out_fd_ = -1;
  std::thread drain_;
  std::string host_;
  unsigned short port_ = 0;
};

// ------------------------------------------------------------------ HTTP (one request per connection)

struct HttpReply {
  int status = 0;  // 0: the request failed (connect, timeout, reset)
  std::string body;
  std::string error;
  double ms = 0;
};

HttpReply http_request(const std::string& host, unsigned short port, http::verb method, const std::string& target,
                       const std::string& token = "", const std::string& body = "",
                       std::chrono::seconds timeout = std::chrono::seconds(10)) {
  const auto t0 = Clock::now();
  asio::io_context ioc;
  beast::tcp_stream stream(ioc);
  auto req = std::make_shared<http::request<http::string_body>>(method, target, 11);
  req->set(http::field::host, host + ":" + std::to_string(port));
  if (!token.empty()) req->set(http::field::authorization, "Bearer " + token);
  if (!body.empty()) req->set(http::field::content_type, "application/json");
  req->body() = body;
  req->prepare_payload();
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  HttpReply out;
  stream.expires_after(timeout);
  stream.async_connect(asio::ip::tcp::endpoint(asio::ip::make_address(host), port), [&](beast::error_code ec) {
    if (ec) {
      out.error = "connect: " + ec.message();
      return;
    }
    http::async_write(stream, *req, [&](beast::error_code ec2, std::size_t) {
      if (ec2) {
        out.error = "write: " + ec2.message();
        return;
      }
      http::async_read(stream, buffer, res, [&](beast::error_code ec3, std::size_t) {
        if (ec3) {
          out.error = "read: " + ec3.message();
          return;
        }
        out.status = static_cast<int>(res.result_int());
        out.body = std::move(res.body());
        beast::error_code ignored;
        stream.socket().shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
      });
    });
  });
  ioc.run();
  out.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return out;
}

// ------------------------------------------------------------------ WebSocket clients

// What one client received, per trial. Guarded by its own mutex (the I/O thread writes, the
// driver reads when it checks a trial).
struct Received {
  std::mutex mutex;
  std::map<std::string, std::vector<std::int64_t>> seqs;  // trial → seqs in arrival order
  std::set<std::string> ended;                            // trials whose trial_done/aborted arrived
  std::int64_t last_seq = 0;
  std::uint64_t out_of_order = 0, messages = 0, binary = 0, bad_json = 0;
  bool subscribed = false, connected = false, disconnected = false;
  std::string disconnect_reason;
};

class SoakClient : public std::enable_shared_from_this<SoakClient> {
 public:
  SoakClient(asio::io_context& ioc, std::string host, unsigned short port, bool frames, const std::atomic<bool>& stopping)
      : ws_(asio::make_strand(ioc)), host_(std::move(host)), port_(port), frames_(frames), stopping_(stopping) {}

  void start() {
    beast::get_lowest_layer(ws_).expires_after(std::chrono::seconds(30));
    beast::get_lowest_layer(ws_).async_connect(
        asio::ip::tcp::endpoint(asio::ip::make_address(host_), port_),
        [self = shared_from_this()](beast::error_code ec) {
          if (ec) return self->lost("connect: " + ec.message());
          beast::get_lowest_layer(self->ws_).expires_never();
          self->ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::client));
          self->ws_.read_message_max(64 << 20);
          self->ws_.async_handshake(self->host_ + ":" + std::to_string(self->port_), "/ws", [self](beast::error_code ec2) {
            if (ec2) return self->lost("handshake: " + ec2.message());
            {
              std::lock_guard lock(self->rx.mutex);
              self->rx.connected = true;
            }
            self->subscribe_text_ = self->frames_ ? R"({"type":"subscribe","topics":["trial","state","frames"]})"
                                                  : R"({"type":"subscribe","topics":["trial","state"]})";
            self->ws_.text(true);
            self->ws_.async_write(asio::buffer(self->subscribe_text_), [self](beast::error_code ec3, std::size_t) {
              if (ec3) return self->lost("subscribe: " + ec3.message());
              self->read();
            });
          });
        });
  }

  void close() {
    asio::post(ws_.get_executor(), [self = shared_from_this()] {
      beast::error_code ignored;
      beast::get_lowest_layer(self->ws_).socket().shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
      beast::get_lowest_layer(self->ws_).close();
    });
  }

  Received rx;

 private:
  void lost(const std::string& why) {
    std::lock_guard lock(rx.mutex);
    if (rx.disconnected) return;
    rx.disconnected = true;
    rx.disconnect_reason = why;
  }

  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        if (!self->stopping_) self->lost("read: " + ec.message());
        return;
      }
      self->on_message();
      self->buffer_.consume(self->buffer_.size());
      self->read();
    });
  }

  void on_message() {
    std::lock_guard lock(rx.mutex);
    ++rx.messages;
    if (ws_.got_binary()) {
      ++rx.binary;
      return;
    }
    const auto j = json::parse(beast::buffers_to_string(buffer_.data()), nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      ++rx.bad_json;
      return;
    }
    if (j.value("type", "") == "subscribed") rx.subscribed = true;
    if (!j.contains("seq") || !j["seq"].is_number_integer()) return;
    const auto seq = j["seq"].get<std::int64_t>();
    if (seq <= rx.last_seq) ++rx.out_of_order;
    rx.last_seq = seq;
    if (!j.contains("trial") || !j["trial"].is_string()) return;
    const std::string trial = j["trial"].get<std::string>();
    rx.seqs[trial].push_back(seq);
    const std::string type = j.value("type", "");
    if (type == "trial_done" || type == "trial_aborted") rx.ended.insert(trial);
  }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::string host_;
  unsigned short port_;
  bool frames_;
  std::string subscribe_text_;
  const std::atomic<bool>& stopping_;
};

// ------------------------------------------------------------------ the run

struct TrialRun {
  std::string id, scenario;
  double started_s = 0;
};

struct Totals {
  std::uint64_t http_failures = 0, http_non_2xx = 0, ws_disconnects = 0, ws_not_connected = 0, out_of_order = 0;
  std::uint64_t bad_json = 0, server_exit = 0, trial_timeouts = 0;
  std::uint64_t missed = 0, expected = 0, received = 0, not_in_store = 0;
  std::uint64_t trials_started = 0, trials_done = 0, trials_aborted = 0, trials_delayed = 0;
  std::vector<std::string> error_samples;  // the first few, for the report
  void note(const std::string& e) {
    if (error_samples.size() < 10) error_samples.push_back(e);
  }
  std::uint64_t errors() const {
    return http_failures + http_non_2xx + ws_disconnects + ws_not_connected + out_of_order + bad_json + server_exit +
           trial_timeouts;
  }
};

bool droppable(const std::string& type) { return type == "frame" || type == "joints" || type == "audio_level"; }

int soak(const Options& o) {
  using namespace startle;
  if (o.clients < 1 || o.clients > 1000) throw cli::UsageError("--clients must be in 1..1000");
  if (!(o.minutes > 0 && o.minutes <= 24 * 60)) throw cli::UsageError("--minutes must be in (0, 1440]");
  if (!(o.trial_every_s >= 1 && o.trial_every_s <= 3600)) throw cli::UsageError("--trial-every-s must be in 1..3600");
  if (o.health_interval_ms < 10 || o.health_interval_ms > 60000) throw cli::UsageError("--health-interval-ms must be in 10..60000");
  for (const auto& kv : o.server_env)
    if (kv.find('=') == std::string::npos || kv.front() == '=') throw cli::UsageError("--server-env wants KEY=VALUE, got '" + kv + "'");
  // The same loader as `serve` (the child loads it again, with the data dir's saved config).
  const auto cfg = config::load_config(o.config.empty() ? config::default_config_path() : fs::path(o.config), o.overrides);
  if (cfg.at("robot.kind").get<std::string>() != "sim") throw cli::UsageError("bench soak runs scenarios: it needs robot.kind = sim");

  char tmpl[] = "/tmp/startle-soak-XXXXXX";
  const char* made = ::mkdtemp(tmpl);
  if (!made) throw std::runtime_error("mkdtemp failed");
  const fs::path dir = made;
  fs::create_directories(dir / "web");
  std::ofstream(dir / "web" / "index.html") << "<!doctype html><title>startle soak</title>";
  std::string token;
  {
    std::random_device rd;
    const char* hex = "0123456789abcdef";
    for (int i = 0; i < 40; ++i) token.push_back(hex[rd() % 16]);
  }

  const double duration_s = o.minutes * 60.0;
  const double warmup_s = std::min(o.warmup_s, duration_s / 2);
  Totals tot;
  json result;
  {
    ServerChild server(o, dir, token);
    const std::string host = server.host();
    const unsigned short port = server.port();
    const pid_t pid = server.pid();
    const auto launch_mem = read_memory(pid);

    // Which scenarios to run.
    std::vector<std::string> scenarios;
    if (!o.scenario.empty()) {
      scenarios.push_back(o.scenario);
    } else {
      const auto r = http_request(host, port, http::verb::get, "/api/scenarios", token);
      const auto j = json::parse(r.body, nullptr, false);
      if (r.status == 200 && j.is_object() && j.contains("scenarios"))
        for (const auto& s : j["scenarios"]) scenarios.push_back(s.value("name", ""));
      if (scenarios.empty()) throw std::runtime_error("the server lists no scenarios: HTTP " + std::to_string(r.status) + " " + r.body);
    }
    const auto health0 = json::parse(http_request(host, port, http::verb::get, "/api/health").body, nullptr, false);
    if (!health0.is_object() || health0.value("controller", false) != true)
      throw std::runtime_error("the server has no fear module: " + server.tail_of_stderr());

    // Clients.
    std::atomic<bool> stopping{false};
    asio::io_context ioc;
    auto work = asio::make_work_guard(ioc);
    std::vector<std::shared_ptr<SoakClient>> clients;
    for (int i = 0; i < o.clients; ++i) {
      clients.push_back(std::make_shared<SoakClient>(ioc, host, port, o.frames, stopping));
      clients.back()->start();
    }
    std::thread io([&] { ioc.run(); });
    const auto connect_deadline = Clock::now() + std::chrono::seconds(60);
    for (auto& c : clients) {
      while (Clock::now() < connect_deadline) {
        {
          std::lock_guard lock(c->rx.mutex);
          if (c->rx.subscribed || c->rx.disconnected) break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    for (auto& c : clients) {
      std::lock_guard lock(c->rx.mutex);
      if (!c->rx.subscribed) {
        ++tot.ws_not_connected;
        tot.note("client did not subscribe: " + c->rx.disconnect_reason);
      }
    }

    const auto t0 = Clock::now();

    // RSS every second.
    std::mutex mem_mutex;
    std::vector<std::pair<double, ProcMemory>> mem;
    std::atomic<bool> sampling{true};
    std::thread sampler([&] {
      while (sampling) {
        const auto m = read_memory(pid);
        if (m.rss_mb > 0) {
          std::lock_guard lock(mem_mutex);
          mem.emplace_back(seconds_since(t0), m);
        }
        std::this_thread::sleep_for(std::chrono::seconds(1));
      }
    });

    // /api/health, continuously.
    std::mutex health_mutex;
    std::vector<double> health_ms;
    std::uint64_t health_fail = 0, health_non200 = 0;
    std::vector<std::string> health_errors;
    std::atomic<bool> polling{true};
    std::thread poller([&] {
      while (polling) {
        const auto r = http_request(host, port, http::verb::get, "/api/health", "", "", std::chrono::seconds(5));
        {
          std::lock_guard lock(health_mutex);
          if (r.status == 0) {
            ++health_fail;
            if (health_errors.size() < 5) health_errors.push_back("health: " + r.error);
          } else if (r.status != 200) {
            ++health_non200;
            if (health_errors.size() < 5) health_errors.push_back("health: HTTP " + std::to_string(r.status));
          } else {
            health_ms.push_back(r.ms);
          }
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(o.health_interval_ms));
      }
    });

    // A trial is over for the bench once some client has its trial_done/aborted and the server is
    // idle again (its final state event follows trial_done).
    auto ended_somewhere = [&](const std::string& id) {
      for (auto& c : clients) {
        std::lock_guard lock(c->rx.mutex);
        if (c->rx.ended.count(id)) return true;
      }
      return false;
    };
    auto server_idle = [&] {
      const auto r = http_request(host, port, http::verb::get, "/api/state", token);
      const auto j = json::parse(r.body, nullptr, false);
      return r.status == 200 && j.is_object() && j.contains("controller") && j["controller"].is_object() &&
             j["controller"].value("trial", json()).is_null();
    };
    std::vector<double> rss_at_trial;
    // Compares what every client received for `t` with what the store has.
    auto verify = [&](const TrialRun& t) {
      const auto r = http_request(host, port, http::verb::get, "/api/trials/" + t.id, token);
      if (r.status != 200) {
        ++(r.status == 0 ? tot.http_failures : tot.http_non_2xx);
        tot.note("GET /api/trials/" + t.id + ": " + (r.status ? std::to_string(r.status) : r.error));
        return;
      }
      const auto rec = json::parse(r.body, nullptr, false);
      if (rec.is_discarded()) {
        ++tot.http_non_2xx;
        return;
      }
      const std::string status = rec.value("status", "");
      if (status == "done") ++tot.trials_done;
      else if (status == "aborted") ++tot.trials_aborted;
      std::set<std::int64_t> stored_all, expected;
      for (const auto& e : rec.value("events", json::array())) {
        const auto seq = e.value("seq", std::int64_t{0});
        stored_all.insert(seq);
        if (!droppable(e.value("type", ""))) expected.insert(seq);
      }
      for (auto& c : clients) {
        std::lock_guard lock(c->rx.mutex);
        const auto it = c->rx.seqs.find(t.id);
        std::set<std::int64_t> got;
        if (it != c->rx.seqs.end()) got.insert(it->second.begin(), it->second.end());
        for (auto s : expected)
          if (!got.count(s)) ++tot.missed;
        for (auto s : got)
          if (!stored_all.count(s)) ++tot.not_in_store;
        tot.expected += expected.size();
        tot.received += got.size();
        if (it != c->rx.seqs.end()) c->rx.seqs.erase(it);  // keep the bench's own memory flat
        c->rx.ended.erase(t.id);
      }
      const auto m = read_memory(pid);
      rss_at_trial.push_back(round2(m.rss_mb));
    };

    std::optional<TrialRun> running;
    std::vector<TrialRun> to_verify;
    std::size_t next_scenario = 0;
    std::uint64_t seed = 1;
    double next_trial_s = std::min(2.0, o.trial_every_s);
    int reported_minute = 0;
    while (seconds_since(t0) < duration_s) {
      if (!server.alive()) {
        ++tot.server_exit;
        tot.note("the server exited: " + server.tail_of_stderr(600));
        break;
      }
      const double now = seconds_since(t0);
      if (running) {
        if (ended_somewhere(running->id) && server_idle()) {
          to_verify.push_back(*running);
          running.reset();
        } else if (now - running->started_s > 120) {
          ++tot.trial_timeouts;
          tot.note("trial " + running->id + " did not end within 120 s");
          to_verify.push_back(*running);
          running.reset();
        }
      }
      if (now >= next_trial_s) {
        if (running) {
          ++tot.trials_delayed;  // still running: start the next one as soon as it ends
        } else {
          // The previous trial has had at least a few seconds to deliver its last events.
          for (const auto& t : to_verify) verify(t);
          to_verify.clear();
          const std::string name = scenarios[next_scenario++ % scenarios.size()];
          const auto r = http_request(host, port, http::verb::post, "/api/scenarios/" + name + "/run", token,
                                      json{{"seed", seed++}}.dump());
          const auto j = json::parse(r.body, nullptr, false);
          if (r.status == 202 && j.is_object() && j.contains("trial_id")) {
            running = TrialRun{j["trial_id"].get<std::string>(), name, seconds_since(t0)};
            ++tot.trials_started;
          } else {
            ++(r.status == 0 ? tot.http_failures : tot.http_non_2xx);
            tot.note("run " + name + ": " + (r.status ? std::to_string(r.status) + " " + r.body.substr(0, 200) : r.error));
          }
          next_trial_s += o.trial_every_s;
          while (next_trial_s < seconds_since(t0)) next_trial_s += o.trial_every_s;
        }
      }
      const int minute = static_cast<int>(seconds_since(t0) / 60);
      if (minute > reported_minute) {
        reported_minute = minute;
        const auto m = read_memory(pid);
        std::vector<double> h;
        {
          std::lock_guard lock(health_mutex);
          h = health_ms;
        }
        std::cerr << "soak: minute " << minute << ": rss " << round2(m.rss_mb) << " MB (anon " << round2(m.anon_mb)
                  << "), trials " << tot.trials_started << ", errors " << tot.errors() << ", missed " << tot.missed
                  << ", health p95 " << round2(percentile(h, 0.95)) << " ms" << std::endl;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    // The last trial: let it finish, then check everything not yet checked.
    if (running && server.alive()) {
      const auto deadline = Clock::now() + std::chrono::seconds(120);
      while (Clock::now() < deadline && !(ended_somewhere(running->id) && server_idle()))
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (!ended_somewhere(running->id)) {
        ++tot.trial_timeouts;
        tot.note("trial " + running->id + " did not end");
      }
      to_verify.push_back(*running);
    }
    std::this_thread::sleep_for(std::chrono::seconds(2));  // trailing state events
    if (server.alive())
      for (const auto& t : to_verify) verify(t);
    const auto end_mem = read_memory(pid);
    const double end_s = seconds_since(t0);

    polling = false;
    poller.join();
    sampling = false;
    sampler.join();
    stopping = true;
    for (auto& c : clients) {
      std::lock_guard lock(c->rx.mutex);
      if (c->rx.disconnected && c->rx.subscribed) {
        ++tot.ws_disconnects;
        tot.note("client disconnected: " + c->rx.disconnect_reason);
      }
      tot.out_of_order += c->rx.out_of_order;
      tot.bad_json += c->rx.bad_json;
    }
    for (auto& c : clients) c->close();
    work.reset();
    for (int i = 0; i < 100 && !ioc.stopped(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ioc.stop();
    io.join();
    const bool was_alive = server.alive();
    const int code = was_alive ? server.stop(SIGTERM) : -1;
    if (!was_alive || code != 0) {
      ++tot.server_exit;
      tot.note("server exit code " + std::to_string(code) + ": " + server.tail_of_stderr(600));
    }
    tot.http_failures += health_fail;
    tot.http_non_2xx += health_non200;
    for (const auto& e : health_errors) tot.note(e);

    // RSS: at the end of the warm-up, at each whole minute, every 10 s, and its trend after the warm-up.
    auto at = [&](double t) {
      ProcMemory best;
      double best_d = 1e18;
      for (const auto& [s, m] : mem)
        if (std::abs(s - t) < best_d) {
          best_d = std::abs(s - t);
          best = m;
        }
      return best;
    };
    json by_minute = json::array(), every_10s = json::array();
    for (int k = 1; k * 60.0 <= end_s + 0.5; ++k) by_minute.push_back(round2(at(k * 60.0).rss_mb));
    for (int k = 0; k * 10.0 <= end_s + 0.5; ++k) every_10s.push_back(round2(at(k * 10.0).rss_mb));
    // Least-squares slope of RSS after the warm-up, in MB per minute.
    double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
    for (const auto& [s, m] : mem)
      if (s >= warmup_s) {
        const double x = s / 60.0;
        sx += x;
        sy += m.rss_mb;
        sxx += x * x;
        sxy += x * m.rss_mb;
        ++n;
      }
    const double slope = n >= 2 && (n * sxx - sx * sx) > 1e-12 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) : 0.0;
    const auto start_mem = at(warmup_s);
    std::vector<double> h;
    {
      std::lock_guard lock(health_mutex);
      h = health_ms;
    }
    double peak = 0;
    for (const auto& [s, m] : mem) peak = std::max(peak, m.rss_mb);
    result = {{"errors", tot.errors()},
              {"missed_events", tot.missed},
              {"rss_mb_start", round2(start_mem.rss_mb)},
              {"rss_mb_end", round2(end_mem.rss_mb)},
              {"health_p95_ms", round2(percentile(h, 0.95))},
              {"rss_mb_by_minute", by_minute},
              {"rss_mb_every_10s", every_10s},
              {"rss_mb_at_trial_end", rss_at_trial},
              {"rss_mb_launch", round2(launch_mem.rss_mb)},
              {"rss_mb_peak", round2(peak)},
              {"rss_growth_mb_after_warmup", round2(end_mem.rss_mb - start_mem.rss_mb)},
              {"rss_slope_mb_per_min_after_warmup", round2(slope)},
              {"rss_anon_mb_start", round2(start_mem.anon_mb)},
              {"rss_anon_mb_end", round2(end_mem.anon_mb)},
              {"warmup_s", warmup_s},
              {"health_p50_ms", round2(percentile(h, 0.5))},
              {"health_max_ms", round2(percentile(h, 1.0))},
              {"health_requests", h.size() + health_fail + health_non200},
              {"clients", o.clients},
              {"minutes", o.minutes},
              {"trial_every_s", o.trial_every_s},
              {"server_env", o.server_env},
              {"trials_started", tot.trials_started},
              {"trials_done", tot.trials_done},
              {"trials_aborted", tot.trials_aborted},
              {"trials_delayed", tot.trials_delayed},
              {"events_expected", tot.expected},
              {"events_received", tot.received},
              {"events_not_in_store", tot.not_in_store},
              {"error_detail",
               {{"http_failures", tot.http_failures}, {"http_non_2xx", tot.http_non_2xx}, {"ws_disconnects", tot.ws_disconnects},
                {"ws_not_connected", tot.ws_not_connected}, {"out_of_order", tot.out_of_order}, {"bad_json", tot.bad_json},
                {"trial_timeouts", tot.trial_timeouts}, {"server_exit", tot.server_exit}, {"samples", tot.error_samples}}},
              {"server_exit_code", code}};
  }
  if (!o.keep_data) {
    std::error_code ec;
    fs::remove_all(dir, ec);
  } else {
    std::cerr << "soak: data kept in " << dir.string() << "\n";
  }
  if (!o.json)
    std::cout << "soak: " << o.clients << " clients, " << o.minutes << " min, a trial every " << o.trial_every_s << " s\n";
  startle::cli::print_result(result, o.json);
  return tot.errors() == 0 && tot.missed == 0 ? 0 : 1;
}

startle::cli::CommandRegistration registration{{"bench", "soak", "Soak the real server: clients, trials, health, RSS", [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("--clients", o->clients, "WebSocket clients (subscribed to trial + state)");
  app.add_option("--minutes", o->minutes, "duration in minutes (fractions allowed, e.g. 0.5)");
  app.add_option("--trial-every-s", o->trial_every_s, "start a scenario run this often (delayed while one is running)");
  app.add_option("--health-interval-ms", o->health_interval_ms, "pause between /api/health requests");
  app.add_option("--warmup-s", o->warmup_s, "rss_mb_start is taken this long after the start (at most half the run)");
  app.add_option("--scenario", o->scenario, "run only this scenario (default: cycle through all)");
  app.add_flag("--frames", o->frames, "clients also subscribe to the frames topic (binary JPEGs)");
  app.add_flag("--keep-data", o->keep_data, "keep the scratch data dir (printed) for inspection");
  app.add_option("--server-env", o->server_env,
                 "KEY=VALUE in the server's environment only (repeatable), e.g. MALLOC_ARENA_MAX=2 or a profiler's LD_PRELOAD");
  startle::cli::add_config_options(app, o->config, o->overrides);
  startle::cli::add_json_flag(app, o->json);
  return [o] { return soak(*o); };
}}};

}  // namespace
