// Persists the EventBus's trial events into the Store: a trial row at trial_started, every
// event, its stage results and timings, the captured views and referenced media files, and the
// final status. record() is synchronous, so a caller that forwards events after recording them
// publishes trial_done only once the trial is committed.
#pragma once
#include <functional>
#include <mutex>
#include <map>
#include <set>
#include <string>

#include "core/pipeline/trial_event.hpp"
#include "core/store/store.hpp"

namespace startle::store {

class TrialRecorder {
 public:
  using SessionProvider = std::function<std::string()>;  // the active study session ("" none)
  TrialRecorder(Store& store, SessionProvider active_session);

  // `data` is the event's payload as JSON (server/events/event_json.hpp: the server converts each
  // event once, for the stream and the store). Returns false (after logging) when the store
  // refused the event; never throws.
  bool record(const pipeline::TrialEvent& e, const nlohmann::json& data);

 private:
  void record_or_throw(const pipeline::TrialEvent& e, const nlohmann::json& data);
  void ensure_trial(const pipeline::TrialEvent& e, const nlohmann::json& data);
  void copy_media(const pipeline::TrialEvent& e);

  Store& store_;
  SessionProvider active_session_;
  std::mutex mutex_;
  std::set<std::string> open_trials_;
  std::map<std::string, int> views_seen_;
};

}  // namespace startle::store
