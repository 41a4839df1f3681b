#include "server/ws/ws_session.hpp"

#include <spdlog/spdlog.h>

#include "core/util/json_limits.hpp"

namespace startle::server {
namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

json to_json(const WsSessionStats& s) {
  return {{"id", s.id},
          {"remote", s.remote},
          {"topics", s.topics},
          {"authorized", s.authorized},
          {"queued", s.queued},
          {"sent_messages", s.sent_messages},
          {"sent_bytes", s.sent_bytes},
          {"dropped_stale", s.dropped_stale},
          {"dropped_rate", s.dropped_rate},
          {"rtt_ms", s.rtt_ms < 0 ? json(nullptr) : json(s.rtt_ms)}};
}

WsSession::WsSession(asio::ip::tcp::socket socket, std::uint64_t id, const WsOptions& options, bool authorized,
                     RequestHandler on_request, ClosedHandler on_closed)
    : ws_(std::move(socket)),
      timer_(ws_.get_executor()),
      id_(id),
      options_(options),
      authorized_(authorized),
      on_request_(std::move(on_request)),
      on_closed_(std::move(on_closed)) {
  beast::error_code ec;
  const auto ep = beast::get_lowest_layer(ws_).socket().remote_endpoint(ec);
  if (!ec) remote_ = ep.address().to_string() + ":" + std::to_string(ep.port());
  topics_ = {kTopicTrial, kTopicState};
  stats_.id = id_;
  stats_.remote = remote_;
  stats_.authorized = authorized_;
  stats_.topics.assign(topics_.begin(), topics_.end());
}

WsSession::~WsSession() = default;

void WsSession::start(Request upgrade_request) {
  auto req = std::make_shared<Request>(std::move(upgrade_request));
  asio::dispatch(ws_.get_executor(), [self = shared_from_this(), req] {
    auto& ws = self->ws_;
    beast::get_lowest_layer(ws).expires_never();  // the websocket stream's own timeouts apply now
    websocket::stream_base::timeout t{};
    t.handshake_timeout = std::chrono::seconds(10);
    t.idle_timeout = websocket::stream_base::none();
    t.keep_alive_pings = false;
    ws.set_option(t);
    ws.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(beast::http::field::server, "startle/" STARTLE_VERSION);
    }));
    ws.read_message_max(self->options_.max_incoming_bytes);
    ws.auto_fragment(false);
    ws.control_callback([weak = std::weak_ptr<WsSession>(self)](websocket::frame_type kind, beast::string_view payload) {
      auto s = weak.lock();
      if (!s || kind != websocket::frame_type::pong || !s->ping_pending_) return;
      if (payload != std::to_string(s->ping_counter_)) return;
      s->ping_pending_ = false;
      const double rtt = std::chrono::duration<double, std::milli>(Clock::now() - s->ping_sent_).count();
      std::lock_guard lock(s->stats_mutex_);
      s->stats_.rtt_ms = rtt;
    });
    ws.async_accept(*req, [self, req](beast::error_code ec) { self->on_accept(ec); });
  });
}

void WsSession::on_accept(beast::error_code ec) {
  if (ec) {
    spdlog::debug("ws {}: handshake failed: {}", id_, ec.message());
    return finish("handshake failed: " + ec.message());
  }
  open_ = true;
  opened_at_ = Clock::now();
  spdlog::debug("ws {}: connected from {}", id_, remote_);
  do_read();
  arm_timer();
  if (!queue_.empty() && !writing_) do_write();
}

void WsSession::do_read() {
  ws_.async_read(read_buffer_, beast::bind_front_handler(&WsSession::on_read, shared_from_this()));
}

void WsSession::on_read(beast::error_code ec, std::size_t) {
  if (ec) {
    if (ec == websocket::error::closed) return finish("client closed the connection");
    if (ec == websocket::error::message_too_big) {
      close_now("message larger than " + std::to_string(options_.max_incoming_bytes) + " bytes",
                websocket::close_code::too_big);
      return finish("message too big");
    }
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
    return finish(closing_ ? "closed by server" : "read failed: " + ec.message());
  }
  json reply;
  try {
    reply = reply_to(beast::buffers_to_string(read_buffer_.data()), ws_.got_text());
  } catch (...) {
    // handle_request answers its own errors; this only catches what escapes it (bad_alloc, a
    // bug): the client gets an error and the session goes on.
    spdlog::error("ws {}: handling a message failed", id_);
    reply = {{"type", "error"}, {"error", "internal error"}, {"detail", nullptr}};
  }
  read_buffer_.consume(read_buffer_.size());
  if (!reply.is_null()) {
    auto m = std::make_shared<OutMessage>();
    m->topic = kTopicReply;
    m->text = std::make_shared<const std::string>(util::dump_safe(reply));
    enqueue(std::move(m));
  }
  if (!closing_) do_read();
}

json WsSession::reply_to(const std::string& text, bool is_text) {
  if (!is_text) return {{"type", "error"}, {"error", "binary messages are not accepted"}, {"detail", nullptr}};
  const auto parsed = util::parse_json_limited(text);
  if (parsed.too_deep) return {{"type", "error"}, {"error", parsed.error}, {"detail", nullptr}};
  if (!parsed.ok() || !parsed.value.is_object())
    return {{"type", "error"}, {"error", "bad JSON: a message must be a JSON object"}, {"detail", nullptr}};
  const json& msg = parsed.value;
  if (awaiting_auth()) {
    // A server with public_read off streams nothing until the client says who it is.
    const std::string type = msg.contains("type") && msg["type"].is_string() ? msg["type"].get<std::string>() : "";
    if (type != "auth" && type != "ping") {
      json r = {{"type", "error"}, {"error", "operator token required: send {\"type\": \"auth\", \"token\": …} first"},
                {"detail", {{"status", 401}}}};
      if (msg.contains("id")) r["id"] = msg["id"];
      return r;
    }
  }
  return on_request_(*this, msg);
}

void WsSession::deliver(OutMessagePtr message) {
  asio::post(ws_.get_executor(), [self = shared_from_this(), m = std::move(message)]() mutable {
    self->enqueue(std::move(m));
  });
}

void WsSession::disconnect(const std::string& reason, websocket::close_code code) {
  asio::post(ws_.get_executor(), [self = shared_from_this(), reason, code] { self->close_now(reason, code); });
}

bool WsSession::subscribed(const std::string& topic) const { return topics_.count(topic) > 0; }

void WsSession::subscribe(const std::string& topic) {
  topics_.insert(topic);
  update_stats();
}

void WsSession::unsubscribe(const std::string& topic) {
  topics_.erase(topic);
  update_stats();
}

void WsSession::set_rate(const std::string& topic, double max_hz) {
  if (max_hz <= 0) min_interval_.erase(topic);
  else
    min_interval_[topic] = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / max_hz));
}

void WsSession::set_authorized(bool a) {
  authorized_ = a;
  update_stats();
}

void WsSession::update_stats() {
  std::lock_guard lock(stats_mutex_);
  stats_.topics.assign(topics_.begin(), topics_.end());
  stats_.authorized = authorized_;
  stats_.queued = queue_.size();
}

WsSessionStats WsSession::stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

void WsSession::enqueue(OutMessagePtr m) {
  if (closing_ || finished_) return;
  if (!m->topic.empty() && !subscribed(m->topic)) return;
  if (!m->topic.empty() && m->topic != kTopicReply && awaiting_auth()) return;
  const auto now = Clock::now();
  if (m->droppable) {
    if (m->rate_limited) {
      auto it = min_interval_.find(m->topic);
      if (it != min_interval_.end()) {
        auto& last = last_accepted_[m->topic];
        if (now - last < it->second) {
          std::lock_guard lock(stats_mutex_);
          ++stats_.dropped_rate;
          return;
        }
        last = now;
      }
    }
    for (auto& q : queue_) {
      if (q->droppable && q->key == m->key) {  // a newer value makes the queued one stale
        q = std::move(m);
        std::lock_guard lock(stats_mutex_);
        ++stats_.dropped_stale;
        return;
      }
    }
    std::size_t droppable = 0;
    for (const auto& q : queue_) droppable += q->droppable ? 1 : 0;
    if (droppable >= options_.max_queued_droppable) {
      // Frames are the big ones: drop the oldest frame first, else the oldest droppable.
      auto victim = std::find_if(queue_.begin(), queue_.end(),
                                 [](const OutMessagePtr& q) { return q->droppable && q->topic == kTopicFrames; });
      if (victim == queue_.end())
        victim = std::find_if(queue_.begin(), queue_.end(), [](const OutMessagePtr& q) { return q->droppable; });
      queue_.erase(victim);
      std::lock_guard lock(stats_mutex_);
      ++stats_.dropped_stale;
    }
    queue_.push_back(std::move(m));
  } else {
    if (queued_events_ + 1 > options_.max_queued_events ||
        queued_event_bytes_ + m->bytes() > options_.max_queued_event_bytes) {
      close_now("client too slow for events: " + std::to_string(queued_events_) + " events (" +
                    std::to_string(queued_event_bytes_) + " bytes) waiting",
                websocket::close_code::policy_error);
      return;
    }
    ++queued_events_;
    queued_event_bytes_ += m->bytes();
    queue_.push_back(std::move(m));
  }
  {
    std::lock_guard lock(stats_mutex_);
    stats_.queued = queue_.size();
  }
  if (open_ && !writing_) do_write();
}

void WsSession::do_write() {
  if (closing_ || queue_.empty()) {
    writing_ = false;
    return;
  }
  in_flight_ = std::move(queue_.front());
  queue_.pop_front();
  if (!in_flight_->droppable) {
    --queued_events_;
    queued_event_bytes_ -= in_flight_->bytes();
  }
  part_ = in_flight_->text ? 0 : 1;
  writing_ = true;
  write_started_ = Clock::now();
  write_part();
}

void WsSession::write_part() {
  const std::string& payload = part_ == 0 ? *in_flight_->text : *in_flight_->binary;
  if (part_ == 0) ws_.text(true);
  else ws_.binary(true);
  ws_.async_write(asio::buffer(payload), beast::bind_front_handler(&WsSession::on_write, shared_from_this()));
}

void WsSession::on_write(beast::error_code ec, std::size_t bytes) {
  if (ec) {
    writing_ = false;
    in_flight_.reset();
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
    return finish(closing_ ? "closed by server" : "write failed: " + ec.message());
  }
  {
    std::lock_guard lock(stats_mutex_);
    stats_.sent_bytes += bytes;
    if (part_ == 1 || !in_flight_->binary) ++stats_.sent_messages;
    stats_.queued = queue_.size();
  }
  if (part_ == 0 && in_flight_->binary) {
    part_ = 1;
    write_part();
    return;
  }
  in_flight_.reset();
  writing_ = false;
  do_write();
}

void WsSession::arm_timer() {
  timer_.expires_after(std::min<std::chrono::milliseconds>(options_.ping_interval, std::chrono::milliseconds(250)));
  timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
    if (!ec) self->on_timer();
  });
}

void WsSession::on_timer() {
  if (finished_) return;
  const auto now = Clock::now();
  if (closing_) {
    if (now - write_started_ > std::chrono::seconds(2)) {  // the close handshake did not finish
      beast::error_code ignored;
      beast::get_lowest_layer(ws_).socket().close(ignored);
    }
    return arm_timer();
  }
  if (awaiting_auth() && now - opened_at_ > options_.auth_timeout) {
    close_now("no valid auth message within " + std::to_string(options_.auth_timeout.count()) + " ms",
              websocket::close_code::policy_error);
    return arm_timer();
  }
  const bool event_waiting = queued_events_ > 0 || (in_flight_ && !in_flight_->droppable);
  if (writing_ && event_waiting && now - write_started_ > options_.event_write_timeout) {
    close_now("client too slow for events: nothing written for " +
                  std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(now - write_started_).count()) +
                  " ms",
              websocket::close_code::policy_error);
    return arm_timer();
  }
  if (open_ && !ping_pending_ && !ping_op_active_ && now - last_ping_ >= options_.ping_interval) {
    ping_pending_ = ping_op_active_ = true;
    ++ping_counter_;
    ping_sent_ = last_ping_ = now;
    auto payload = std::make_shared<std::string>(std::to_string(ping_counter_));
    ws_.async_ping(websocket::ping_data(payload->c_str()), [self = shared_from_this(), payload](beast::error_code) {
      self->ping_op_active_ = false;
    });
  } else if (ping_pending_ && now - ping_sent_ > std::chrono::seconds(30)) {
    ping_pending_ = false;  // lost pong: try again rather than never measuring again
  }
  arm_timer();
}

void WsSession::close_now(const std::string& reason, websocket::close_code code) {
  if (closing_ || finished_) return;
  closing_ = true;
  queue_.clear();
  queued_events_ = queued_event_bytes_ = 0;
  if (code == websocket::close_code::policy_error || code == websocket::close_code::too_big)
    spdlog::warn("ws {} ({}): disconnecting: {}", id_, remote_, reason);
  {
    std::lock_guard lock(stats_mutex_);
    stats_.queued = 0;
  }
  close_reason_ = reason;
  if (!open_) {
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
    return;
  }
  if (writing_) {
    // A write is stuck on this client: the close frame could never go out behind it.
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
    beast::get_lowest_layer(ws_).socket().close(ignored);
    return;
  }
  writing_ = true;
  write_started_ = Clock::now();
  websocket::close_reason cr(code);
  cr.reason = reason.substr(0, 120);  // a close frame's payload is at most 125 bytes
  ws_.async_close(cr, [self = shared_from_this()](beast::error_code) {
    self->writing_ = false;
    beast::error_code ignored;
    beast::get_lowest_layer(self->ws_).socket().close(ignored);
  });
}

void WsSession::finish(const std::string& reason) {
  if (finished_) return;
  finished_ = true;
  timer_.cancel();
  const std::string why = close_reason_.empty() ? reason : close_reason_;
  spdlog::debug("ws {}: closed: {}", id_, why);
  if (on_closed_) on_closed_(id_, why);
}

}  // namespace startle::server
