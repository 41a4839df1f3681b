// "Loud AND sudden" onset detection on a mono stream: short-frame level in dBFS against an
// adaptive noise floor (statistics of the last seconds, frozen during events); a trigger
// needs the sound's own level (frame power minus the mean floor power) above an absolute
// threshold AND a rise of ≥ rise_db within rise_window_s. The onset time is then refined to
// the sample where the 1 ms power envelope emerges from the floor (a change-point search).
// When the sound's first 10 ms are no louder than the background's own loudest moments, the
// start may be a background burst the sound landed on: the detector then also reports where
// the level jumps from that plateau, and the caller (which has all four mics) decides.
#pragma once
#include <cstddef>
#include <deque>
#include <vector>

namespace startle::audio {

struct OnsetConfig {
  int sample_rate = 16000;
  double frame_s = 0.005;
  double threshold_dbfs = -45;  // absolute level the sound (floor power removed) must reach
  double rise_db = 10;          // above the floor and above the quietest frame of the rise window
  double rise_window_s = 0.05;  // "within ≤ Y ms": slower fade-ins are not sudden
  double refractory_s = 2.0;    // no new trigger (and floor frozen) this long after one
  double floor_window_s = 3.0;  // history of the adaptive floor
  double floor_percentile = 0.3;
  double emerge_db = 5;           // refined onset: where the sound emerges this far above the floor
  double refine_window_s = 0.1;   // searched back from the trigger frame for that point
};

// NAOqi-like sensitivity 0..1 (1 = most sensitive) mapped onto threshold and rise:
// threshold_dbfs = −25 − 40·s, rise_db = 16 − 12·s (s = 0.5: −45 dBFS and 10 dB); both fall
// monotonically, so a higher sensitivity accepts every sound a lower one accepts.
// −45 dBFS is ≈ 75 dB SPL for a typical MEMS mic (−26 dBFS at 94 dB SPL; NAO's own
// sensitivity is not documented in nao.md), so ordinary speech-level background stays below it.
OnsetConfig apply_sensitivity(OnsetConfig config, double sensitivity);

struct Onset {
  std::size_t sample = 0;    // index since the first sample pushed
  std::size_t trigger_sample = 0;  // end of the frame that triggered (the decision time)
  // Where the level jumps from a background-like plateau that starts at `sample` (0: none);
  // `sample` < jump_sample < trigger_sample. SoundWatcher keeps `sample` unless the plateau
  // comes from another direction than the sound after the jump.
  std::size_t jump_sample = 0;
  double level_dbfs = 0;     // level of the triggering frame
  double floor_dbfs = 0;     // noise floor (low percentile) at the time
};

class OnsetDetector {
 public:
  explicit OnsetDetector(const OnsetConfig& config);

  // Consecutive samples of the stream; returns the onsets whose trigger frame completed.
  std::vector<Onset> push(const float* samples, std::size_t count);
  std::vector<Onset> push(const std::vector<float>& samples) { return push(samples.data(), samples.size()); }

  void set_config(const OnsetConfig& config);  // keeps the floor history
  const OnsetConfig& config() const { return config_; }
  double noise_floor_dbfs() const;       // the low percentile (trigger reference)
  double mean_floor_power() const;       // mean frame power of the history (linear)
  std::size_t samples_seen() const { return seen_; }
  void reset();

 private:
  void process_frame();
  std::size_t refine(double background_power) const;  // index into recent_
  // The jump from the plateau at recent_[start...] if that plateau is background-like, else 0.
  std::size_t jump_from_plateau(std::size_t start, double floor_power) const;

  OnsetConfig config_;
  std::size_t frame_len_ = 80;
  std::size_t seen_ = 0;
  std::vector<float> partial_;
  std::deque<float> recent_;          // last samples, for the sample-accurate refinement
  std::deque<double> recent_levels_;  // rise window
  std::deque<double> floor_levels_;   // floor history (not updated during events), dB
  std::deque<double> floor_powers_;   // the same, linear, with their running sum
  double floor_power_sum_ = 0;
  std::size_t frames_since_resum_ = 0;
  std::size_t refractory_until_ = 0;  // sample index
  bool have_triggered_ = false;
  std::vector<Onset> found_;
};

}  // namespace startle::audio
