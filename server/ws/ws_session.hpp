// One WebSocket client of /ws. All its state lives on its strand: one write in flight (Beast's
// rule), a bounded queue where stale droppable messages are replaced or dropped first and trial
// events never are, per-topic rate caps, ping round-trip time, and a disconnect with a reason
// when the client cannot keep up with events. deliver() is thread-safe and never blocks.
#pragma once
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include <algorithm>
#include <atomic>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "server/http/router.hpp"
#include "server/ws/out_message.hpp"

namespace startle::server {

struct WsOptions {
  std::size_t max_queued_droppable = 8;               // latest-value messages waiting per client
  std::size_t max_queued_events = 1024;               // events waiting before the client is cut off
  std::size_t max_queued_event_bytes = 16 << 20;
  std::chrono::milliseconds event_write_timeout{5000};  // an event unwritable this long: disconnect
  std::chrono::milliseconds ping_interval{2000};
  std::size_t max_incoming_bytes = 64 * 1024;
  bool auth_required_for_read = false;  // public_read off: nothing is streamed before a valid auth
  std::chrono::milliseconds auth_timeout{10000};  // ... and a client that never sends one is closed
};

struct WsSessionStats {
  std::uint64_t id = 0;
  std::string remote;
  std::vector<std::string> topics;
  bool authorized = false;
  std::size_t queued = 0;
  std::uint64_t sent_messages = 0, sent_bytes = 0;
  std::uint64_t dropped_stale = 0, dropped_rate = 0;
  double rtt_ms = -1;  // last ping round trip, -1 before the first pong
};

nlohmann::json to_json(const WsSessionStats& s);

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  // Handles a parsed client request; returns the reply (or null for none). Runs on the strand.
  using RequestHandler = std::function<nlohmann::json(WsSession&, const nlohmann::json&)>;
  using ClosedHandler = std::function<void(std::uint64_t id, const std::string& reason)>;

  WsSession(boost::asio::ip::tcp::socket socket, std::uint64_t id, const WsOptions& options, bool authorized,
            RequestHandler on_request, ClosedHandler on_closed);
  ~WsSession();

  void start(Request upgrade_request);
  void deliver(OutMessagePtr message);  // any thread
  void disconnect(const std::string& reason, boost::beast::websocket::close_code code =
                                                 boost::beast::websocket::close_code::policy_error);  // any thread

  std::uint64_t id() const { return id_; }
  WsSessionStats stats() const;  // any thread

  // Strand-only (called from the request handler).
  bool subscribed(const std::string& topic) const;
  void subscribe(const std::string& topic);
  void unsubscribe(const std::string& topic);
  void set_rate(const std::string& topic, double max_hz);
  bool authorized() const { return authorized_; }
  void set_authorized(bool a);

 private:
  void on_accept(boost::beast::error_code ec);
  void do_read();
  void on_read(boost::beast::error_code ec, std::size_t);
  nlohmann::json reply_to(const std::string& text, bool is_text);
  bool awaiting_auth() const { return options_.auth_required_for_read && !authorized_; }
  void enqueue(OutMessagePtr m);
  void do_write();
  void write_part();
  void on_write(boost::beast::error_code ec, std::size_t bytes);
  void arm_timer();
  void on_timer();
  void close_now(const std::string& reason, boost::beast::websocket::close_code code);
  void finish(const std::string& reason);
  void update_stats();

  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
  boost::asio::steady_timer timer_;
  std::uint64_t id_;
  WsOptions options_;
  bool authorized_;
  RequestHandler on_request_;
  ClosedHandler on_closed_;
  std::string remote_;

  boost::beast::flat_buffer read_buffer_;
  std::deque<OutMessagePtr> queue_;
  std::size_t queued_events_ = 0, queued_event_bytes_ = 0;
  OutMessagePtr in_flight_;
  int part_ = 0;  // 0: text part, 1: binary part of in_flight_
  bool writing_ = false;
  std::chrono::steady_clock::time_point write_started_, opened_at_;
  bool open_ = false, closing_ = false, finished_ = false;
  std::string close_reason_;
  std::set<std::string> topics_;
  std::map<std::string, std::chrono::steady_clock::duration> min_interval_;
  std::map<std::string, std::chrono::steady_clock::time_point> last_accepted_;
  std::uint64_t ping_counter_ = 0;
  bool ping_pending_ = false;    // awaiting the pong
  bool ping_op_active_ = false;  // async_ping not yet completed (only one at a time)
  std::chrono::steady_clock::time_point ping_sent_, last_ping_;

  mutable std::mutex stats_mutex_;
  WsSessionStats stats_;
};

}  // namespace startle::server
