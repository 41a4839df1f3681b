// Watches the robot's 4-channel microphone stream: a ring buffer with pre-roll, the onset
// detector on the mono mix and the DOA. Emits LoudSound as soon as an onset is detected and
// localised (on a short early window), RefinedDirection once the full DOA window (doa.window_s)
// has arrived, and, once ≥ post_onset_s has arrived, the CapturedClip (pre-roll + sound) for the
// classifier, with that refined direction.
#pragma once
#include <cstddef>
#include <deque>
#include <optional>
#include <variant>
#include <vector>

#include "core/audio/audio_clip.hpp"
#include "core/audio/doa.hpp"
#include "core/audio/mic_array.hpp"
#include "core/audio/noise_suppressor.hpp"
#include "core/audio/onset_detector.hpp"

namespace startle::audio {

struct WatcherConfig {
  int sample_rate = 16000;
  double pre_roll_s = 1.0;           // clip starts this long before the onset
  double post_onset_s = 2.5;         // and ends this long after it (≥ 2 s)
  // Early clips (pre-roll + each of these after the onset, increasing) come first, so the
  // classifier can decide before the full clip has arrived; points ≥ post_onset_s are covered by
  // the full clip. Empty: the full clip only.
  std::vector<double> early_clips_s = {1.0, 1.4, 2.0};
  double doa_early_window_s = 0.015; // LoudSound localises on this much audio after the onset...
  // ...unless that direction could as well be its front/back mirror (DoaResult::front_back_margin
  // below this): then it waits for more audio, up to doa_early_max_window_s, until the margin is
  // reached. A knock's first 20 ms are the knuckle's low thump, which NAO's 10 cm array cannot
  // tell from its mirror; 15 ms more hold the click that it can. 0: never wait.
  double doa_early_min_front_back = 0.18;
  double doa_early_max_window_s = 0.05;
  double sensitivity = 0.5;          // 0..1, applied onto `onset` (see apply_sensitivity)
  double max_gap_s = 0.05;           // larger timestamp jumps restart the stream
  OnsetConfig onset;                 // threshold/rise are overwritten by `sensitivity`
  SuppressorConfig suppressor;       // enabled: onsets, DOA and clips see the suppressed stream
  DoaConfig doa;                     // window_s: RefinedDirection's (and CapturedClip's) DOA
};

struct LoudSound {
  double t0_s = 0;  // onset time (stream clock, sample-accurate)
  double azimuth_deg = 0;
  double elevation_deg = 0;
  double confidence = 0;
  double level_dbfs = 0;
};

// The direction of an announced sound on the full DOA window, as soon as that audio is in. The
// 15 ms LoudSound window is short enough for the robot to turn at once but can be wrong for a
// sustained, tonal sound in a reverberant room (a baby's cry: its reflections are as coherent as
// the direct sound), so the trial re-aims its turn when this one differs.
struct RefinedDirection {
  double t0_s = 0;  // the LoudSound's onset
  double azimuth_deg = 0;
  double elevation_deg = 0;
  double confidence = 0;  // 0: too little audio to localise
};

struct CapturedClip {
  double t0_s = 0;
  double clip_start_s = 0;
  AudioClip clip;  // 4-ch, from pre-roll to post_onset_s after the onset
  // Refined direction from the full DOA window (an addition to the shared contract).
  double azimuth_deg = 0;
  double elevation_deg = 0;
  double confidence = 0;
  bool early = false;  // an early clip (one of early_clips_s after the onset); the full one follows
};

using WatcherEvent = std::variant<LoudSound, RefinedDirection, CapturedClip>;

class SoundWatcher {
 public:
  SoundWatcher(const WatcherConfig& config, const MicArray& mics);

  // `block`: 4 channels (front, rear, left, right) at config.sample_rate, any length.
  // Throws AudioError on a wrong channel count/rate or unequal channels.
  std::vector<WatcherEvent> push(double block_start_time_s, const AudioClip& block);

  void set_sensitivity(double sensitivity);  // 0..1
  double sensitivity() const { return config_.sensitivity; }
  double noise_floor_dbfs() const { return detector_.noise_floor_dbfs(); }
  const WatcherConfig& config() const { return config_; }
  void reset();

 private:
  struct Pending {
    Onset onset;
    bool announced = false;
    std::size_t early_end = 0;  // the last audio the unannounced sound's direction was found on (0: none yet)
    std::size_t early_clips_sent = 0;  // of config.early_clips_s
    LoudSound sound;  // as announced
    std::optional<RefinedDirection> refined;  // sent once doa.window_s after the onset is in
  };
  double time_of(std::size_t sample) const { return origin_time_s_ + static_cast<double>(sample) / config_.sample_rate; }
  AudioClip extract(std::size_t begin, std::size_t end) const;  // absolute sample indices
  RefinedDirection refined_direction(double t0_s, std::size_t onset_sample) const;  // full DOA window
  std::vector<WatcherEvent> process(const AudioClip& block);   // continuous with what came before
  // Whether the plateau [onset.sample, onset.jump_sample) comes from another direction than
  // the sound after the jump (then it was background that the sound landed on).
  bool plateau_is_another_source(const Onset& onset) const;

  WatcherConfig config_;
  MicArray mics_;
  OnsetDetector detector_;
  Doa early_doa_;
  Doa longer_early_doa_;  // doa_early_max_window_s: when the first window's direction is ambiguous
  Doa full_doa_;
  std::array<std::deque<float>, 4> ring_;
  std::size_t ring_start_ = 0;  // absolute index of ring_[*].front()
  std::size_t capacity_ = 0;
  std::size_t total_ = 0;       // samples processed since the (re)start
  std::size_t received_ = 0;    // samples received (ahead of total_ by what the suppressor holds)
  std::optional<NoiseSuppressor> suppressor_;
  bool started_ = false;
  double origin_time_s_ = 0;
  std::deque<Pending> pending_;
};

}  // namespace startle::audio
