#include "server/ws/stream_hub.hpp"

#include "server/events/event_json.hpp"

#include <boost/beast/websocket.hpp>
#include <spdlog/spdlog.h>

#include <chrono>

#include "server/http/http_util.hpp"
#include "server/ws/frame_header.hpp"

namespace startle::server {
using nlohmann::json;
namespace ev = pipeline::event;
namespace websocket = boost::beast::websocket;

std::string topic_for_event(const std::string& type) {
  if (type == ev::kFrame) return kTopicFrames;
  if (type == ev::kAudioLevel) return kTopicAudioLevel;
  if (type == ev::kJoints) return kTopicJoints;
  if (type == ev::kState) return kTopicState;
  return kTopicTrial;
}

namespace {

const std::vector<std::string>& known_topics() {
  static const std::vector<std::string> t = {kTopicTrial, kTopicFrames, kTopicAudioLevel, kTopicJoints, kTopicState};
  return t;
}

bool is_known_topic(const std::string& t) {
  const auto& k = known_topics();
  return std::find(k.begin(), k.end(), t) != k.end();
}

json error_reply(const std::string& error, const json& detail = nullptr) {
  return {{"type", "error"}, {"error", error}, {"detail", detail}};
}

std::vector<std::string> topics_of(const json& msg) {
  if (!msg.contains("topics") || !msg["topics"].is_array()) throw std::invalid_argument("'topics' must be an array of strings");
  std::vector<std::string> out;
  for (const auto& t : msg["topics"]) {
    if (!t.is_string()) throw std::invalid_argument("'topics' must be an array of strings");
    if (!is_known_topic(t.get<std::string>())) throw std::invalid_argument("unknown topic '" + t.get<std::string>() + "'");
    out.push_back(t.get<std::string>());
  }
  return out;
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

StreamHub::StreamHub(const StreamHubOptions& options, TokenCheck token_ok, ControlHandler control)
    : options_(options), token_ok_(std::move(token_ok)), control_(std::move(control)) {}

StreamHub::~StreamHub() = default;

std::optional<Response> StreamHub::check_upgrade(const Request& req) const {
  const std::string origin(req[http::field::origin]);
  if (!origin.empty()) {
    const std::string host(req[http::field::host]);
    bool ok = origin == "http://" + host || origin == "https://" + host;
    for (const auto& allowed : options_.allowed_origins) ok = ok || allowed == "*" || allowed == origin;
    if (!ok)
      return error_response(req, http::status::forbidden, "origin not allowed", {{"origin", origin}});
  }
  // Without public_read a client without a header token is still let in: browsers cannot set
  // headers on a WebSocket, so they authorise with a first "auth" message, and the session
  // streams nothing before it (WsOptions::auth_required_for_read).
  const std::string token = request_token(req);
  if (!token.empty() && !token_ok_(token))
    return error_response(req, http::status::unauthorized, "invalid operator token");
  return std::nullopt;
}

void StreamHub::accept_upgrade(boost::asio::ip::tcp::socket socket, Request req) {
  const std::string token = request_token(req);
  const bool authorized = !token.empty() && token_ok_(token);
  const auto id = next_id_++;
  WsOptions ws_options = options_.ws;
  ws_options.auth_required_for_read = !options_.public_read;
  auto session = std::make_shared<WsSession>(
      std::move(socket), id, ws_options, authorized,
      [this](WsSession& s, const json& m) { return handle_request(s, m); },
      [this](std::uint64_t closed_id, const std::string& reason) { on_closed(closed_id, reason); });
  {
    std::lock_guard lock(mutex_);
    if (closed_) return;  // shutting down: the socket closes with the session object
    sessions_[id] = session;
  }
  session->start(std::move(req));
}

void StreamHub::on_closed(std::uint64_t id, const std::string& reason) {
  std::shared_ptr<WsSession> session;
  {
    std::lock_guard lock(mutex_);
    if (auto it = sessions_.find(id); it != sessions_.end()) session = it->second.lock();
  }
  json entry = {{"id", id}, {"reason", reason}, {"at", now_s()}};
  if (session) {  // what the client got before it went, e.g. how many stale frames it lost
    const auto st = session->stats();
    entry["sent_messages"] = st.sent_messages;
    entry["dropped_stale"] = st.dropped_stale;
  }
  std::lock_guard lock(mutex_);
  sessions_.erase(id);
  recent_disconnects_.push_back(std::move(entry));
  while (recent_disconnects_.size() > 20) recent_disconnects_.pop_front();
}

std::vector<std::shared_ptr<WsSession>> StreamHub::sessions() const {
  std::vector<std::shared_ptr<WsSession>> out;
  std::lock_guard lock(mutex_);
  for (const auto& [id, weak] : sessions_)
    if (auto s = weak.lock()) out.push_back(std::move(s));
  return out;
}

bool StreamHub::has_subscribers(const std::string& topic) const {
  for (const auto& s : sessions()) {
    const auto st = s->stats();
    if (std::find(st.topics.begin(), st.topics.end(), topic) != st.topics.end()) return true;
  }
  return false;
}

std::size_t StreamHub::client_count() const {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

void StreamHub::publish_message(OutMessagePtr m) {
  ++published_;
  for (auto& s : sessions()) s->deliver(m);
}

void StreamHub::publish(const pipeline::TrialEvent& e) { publish(e, event_data(e)); }

void StreamHub::publish_state(json data) {
  pipeline::TrialEvent e;
  e.type = ev::kState;
  e.seq = -1;  // not from the bus: outside its sequence
  publish(e, std::move(data));
}

void StreamHub::publish(const pipeline::TrialEvent& e, json j) {
  auto m = std::make_shared<OutMessage>();
  m->topic = topic_for_event(e.type);
  if (!j.is_object()) j = json{{"data", std::move(j)}};
  j["type"] = e.type;
  j["trial"] = e.trial_id.empty() ? json(nullptr) : json(e.trial_id);
  j["t"] = e.t;
  j["seq"] = e.seq;
  const int view = j.contains("view") && j["view"].is_number_integer() ? j["view"].get<int>() : -1;
  const std::string view_key = e.trial_id + "/" + std::to_string(view);
  if (e.type == ev::kFrame) {
    m->droppable = true;
    m->key = "frame:" + view_key;
    m->rate_limited = e.trial_id.empty();
    j["frame_id"] = e.seq;
    if (e.jpeg) {
      FrameHeader h;
      h.frame_id = static_cast<std::uint64_t>(e.seq);
      h.t = e.t;
      h.view = static_cast<std::int16_t>(view);
      h.head_yaw_deg = j.contains("head_yaw_deg") && j["head_yaw_deg"].is_number() ? j["head_yaw_deg"].get<float>() : 0.f;
      h.trial_id = e.trial_id;
      const std::string_view jpeg(reinterpret_cast<const char*>(e.jpeg->data()), e.jpeg->size());
      m->binary = std::make_shared<const std::string>(encode_frame(h, jpeg));
      j["bytes"] = e.jpeg->size();
    }
    std::lock_guard lock(mutex_);
    last_frame_id_[view_key] = static_cast<std::uint64_t>(e.seq);
  } else if (e.droppable()) {
    m->droppable = true;
    m->key = e.type;
    m->rate_limited = true;
  } else if (e.type == ev::kDetections && !j.contains("frame_id")) {
    std::lock_guard lock(mutex_);
    auto it = last_frame_id_.find(view_key);
    if (it != last_frame_id_.end()) j["frame_id"] = it->second;
  }
  if (e.type == ev::kTrialDone || e.type == ev::kTrialAborted) {
    std::lock_guard lock(mutex_);
    for (auto it = last_frame_id_.begin(); it != last_frame_id_.end();)
      it = it->first.rfind(e.trial_id + "/", 0) == 0 ? last_frame_id_.erase(it) : std::next(it);
  }
  m->text = std::make_shared<const std::string>(j.dump(-1, ' ', false, json::error_handler_t::replace));
  publish_message(std::move(m));
}

json StreamHub::handle_request(WsSession& s, const json& msg) {
  const std::string type = msg.contains("type") && msg["type"].is_string() ? msg["type"].get<std::string>() : "";
  json reply;
  try {
    if (type == "subscribe" || type == "unsubscribe") {
      for (const auto& t : topics_of(msg)) type == "subscribe" ? s.subscribe(t) : s.unsubscribe(t);
      const auto st = s.stats();
      reply = {{"type", "subscribed"}, {"topics", st.topics}};
    } else if (type == "set_rate") {
      if (!msg.contains("topic") || !msg["topic"].is_string()) throw std::invalid_argument("'topic' must be a string");
      if (!msg.contains("max_hz") || !msg["max_hz"].is_number()) throw std::invalid_argument("'max_hz' must be a number");
      const auto topic = msg["topic"].get<std::string>();
      const double hz = msg["max_hz"].get<double>();
      if (topic != kTopicFrames && topic != kTopicAudioLevel && topic != kTopicJoints)
        throw std::invalid_argument("only frames, audio_level and joints can be rate-capped");
      if (!(hz >= 0 && hz <= 1000)) throw std::invalid_argument("'max_hz' must be in [0, 1000] (0: no cap)");
      s.set_rate(topic, hz);
      reply = {{"type", "rate"}, {"topic", topic}, {"max_hz", hz}};
    } else if (type == "ping") {
      reply = {{"type", "pong"}, {"server_time", now_s()}};
      if (msg.contains("t")) reply["t"] = msg["t"];
    } else if (type == "auth") {
      const bool ok = msg.contains("token") && msg["token"].is_string() && token_ok_(msg["token"].get<std::string>());
      if (ok) s.set_authorized(true);
      reply = ok ? json{{"type", "auth"}, {"ok", true}} : error_reply("invalid operator token", {{"status", 401}});
    } else if (type == "stats") {
      reply = to_json(s.stats());
      reply["type"] = "stats";
    } else if (type == "control") {
      if (!s.authorized()) {
        reply = error_reply("operator token required for control messages", {{"status", 401}});
      } else if (!control_) {
        reply = error_reply("no trial controller in this server", {{"status", 503}});
      } else {
        reply = {{"type", "control_result"}, {"ok", true}, {"result", control_(msg)}};
      }
    } else {
      reply = error_reply("unknown message type", {{"type", type}});
    }
  } catch (const HttpError& e) {
    reply = error_reply(e.what(), {{"status", static_cast<int>(e.status)}, {"detail", e.detail}});
  } catch (const std::exception& e) {
    reply = error_reply(e.what());
  }
  if (msg.contains("id")) reply["id"] = msg["id"];
  return reply;
}

json StreamHub::stats() const {
  json clients = json::array();
  for (const auto& s : sessions()) clients.push_back(to_json(s->stats()));
  std::lock_guard lock(mutex_);
  return {{"clients", clients}, {"published", published_.load()},
          {"recent_disconnects", json(std::vector<json>(recent_disconnects_.begin(), recent_disconnects_.end()))}};
}

void StreamHub::close_all(const std::string& reason) {
  std::vector<std::shared_ptr<WsSession>> all;
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  for (auto& s : sessions()) s->disconnect(reason, websocket::close_code::going_away);
}

}  // namespace startle::server
