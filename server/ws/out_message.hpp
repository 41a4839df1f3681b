// One message the server sends to WebSocket clients, built once and shared by every client's
// queue: a text (JSON) and/or a binary part, its topic, and whether a slow client may drop it.
#pragma once
#include <chrono>
#include <memory>
#include <string>

namespace startle::server {

// Topics a client can subscribe to.
inline constexpr const char* kTopicTrial = "trial";
inline constexpr const char* kTopicFrames = "frames";
inline constexpr const char* kTopicAudioLevel = "audio_level";
inline constexpr const char* kTopicJoints = "joints";
inline constexpr const char* kTopicState = "state";
inline constexpr const char* kTopicReply = "";  // replies to one client's own requests

struct OutMessage {
  std::string topic;
  // Droppable messages are latest-value streams: a queued one with the same key is stale once a
  // newer one arrives. Non-droppable messages (trial events, state, replies) are never dropped.
  bool droppable = false;
  std::string key;
  // A live-view frame obeys the client's rate cap; a trial's captured views do not.
  bool rate_limited = false;
  std::shared_ptr<const std::string> text;    // sent first when present
  std::shared_ptr<const std::string> binary;  // then this, as a binary message
  std::chrono::steady_clock::time_point created = std::chrono::steady_clock::now();

  std::size_t bytes() const { return (text ? text->size() : 0) + (binary ? binary->size() : 0); }
};

using OutMessagePtr = std::shared_ptr<const OutMessage>;

}  // namespace startle::server
