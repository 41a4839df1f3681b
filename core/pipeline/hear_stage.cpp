#include "core/pipeline/hear_stage.hpp"

#include <algorithm>
#include <stdexcept>

namespace startle::pipeline {

std::string Heard::top_class() const {
  const auto it = std::max_element(probabilities.begin(), probabilities.end());
  return it == probabilities.end() ? "" : class_names[static_cast<std::size_t>(it - probabilities.begin())];
}

float Heard::top_probability() const {
  const auto it = std::max_element(probabilities.begin(), probabilities.end());
  return it == probabilities.end() ? 0.0f : *it;
}

std::optional<Heard> hear(const SoundClassifierPort& classifier, const TrialGuard& guard, const HearParams& params) {
  const auto until = Clock::now() + seconds(params.clip_timeout_s);
  std::optional<Heard> best;
  while (true) {
    auto clip = guard.trial().take_clip(until);
    if (guard.trial().aborted()) return std::nullopt;
    if (!clip) {
      if (best) return best;  // an unsure early decision beats none when the full clip never came
      throw std::runtime_error("no clip captured within " + std::to_string(params.clip_timeout_s) + " s");
    }
    Heard h;
    h.clip_wait_ms = guard.rel() * 1000.0;
    const auto w = Clock::now();
    h.probabilities = classifier.classify(clip->clip);
    h.classification_ms = ms_since(w) + (best ? best->classification_ms : 0.0);
    h.clips_classified = best ? best->clips_classified + 1 : 1;
    h.class_names = classifier.class_names();
    if (h.probabilities.size() != h.class_names.size())
      throw std::runtime_error("classifier returned the wrong number of probabilities");
    h.early = clip->early;
    h.clip = std::move(*clip);
    // The clip classified before this one, when it was an early one too (a full clip always decides).
    const std::vector<float> previous = best && best->early ? best->probabilities : std::vector<float>{};
    best = std::move(h);
    if (!best->early || early_clip_decides(params.early, best->probabilities, previous)) return best;
  }
}

}  // namespace startle::pipeline
