// The /ws endpoint: checks the upgrade (Origin, optional token), owns the client sessions, turns
// TrialEvents into WebSocket messages once (JSON text; frames as binary with a small header) and
// hands them to every subscribed client without waiting for any of them. Client requests
// (subscribe, set_rate, ping, auth, control) are answered here.
#pragma once
#include <atomic>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/trial_event.hpp"
#include "server/http/http_server.hpp"
#include "server/ws/ws_session.hpp"

namespace startle::server {

struct StreamHubOptions {
  WsOptions ws;
  std::vector<std::string> allowed_origins;  // besides same-origin; "*" allows any
  bool public_read = true;                    // stream without the token
};

// The topic a TrialEvent type is streamed on.
std::string topic_for_event(const std::string& type);

class StreamHub : public UpgradeHandler {
 public:
  // control(action message) → result JSON; throws HttpError for a refused action.
  using ControlHandler = std::function<nlohmann::json(const nlohmann::json&)>;
  using TokenCheck = std::function<bool(const std::string&)>;

  StreamHub(const StreamHubOptions& options, TokenCheck token_ok, ControlHandler control);
  ~StreamHub() override;

  std::optional<Response> check_upgrade(const Request& req) const override;
  void accept_upgrade(boost::asio::ip::tcp::socket socket, Request req) override;

  // Any thread, never blocks on a client. `data`: the event's payload as JSON (event_data(e);
  // the server converts each event once, for the store and the stream).
  void publish(const pipeline::TrialEvent& e, nlohmann::json data);
  void publish(const pipeline::TrialEvent& e);
  // A "state" message from the server itself (the e-stop latch beside the controller's state).
  void publish_state(nlohmann::json data);
  void publish_message(OutMessagePtr m);

  nlohmann::json stats() const;
  std::size_t client_count() const;
  // Whether any connected client subscribes to `topic` (and may read it), e.g. to produce live
  // frames only while someone watches.
  bool has_subscribers(const std::string& topic) const;
  void close_all(const std::string& reason);

 private:
  nlohmann::json handle_request(WsSession& s, const nlohmann::json& msg);
  void on_closed(std::uint64_t id, const std::string& reason);
  std::vector<std::shared_ptr<WsSession>> sessions() const;

  StreamHubOptions options_;
  TokenCheck token_ok_;
  ControlHandler control_;
  mutable std::mutex mutex_;
  std::map<std::uint64_t, std::weak_ptr<WsSession>> sessions_;
  std::deque<nlohmann::json> recent_disconnects_;
  std::atomic<std::uint64_t> next_id_{1};
  std::atomic<std::uint64_t> published_{0};
  std::map<std::string, std::uint64_t> last_frame_id_;  // trial/view → frame id, for detections
  bool closed_ = false;
};

}  // namespace startle::server
