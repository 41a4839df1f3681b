// The onset evaluation behind `startle eval onset`: real clips placed over a realistic
// background, streamed through SoundWatcher in blocks and compared with a ground-truth onset
// computed from the clean clip alone; false alarms on the looped background recordings.
//
// Placement: each clip is scaled so its loudest 5 ms frame is `rise` dB (uniform in
// [min_rise_db, max_rise_db]) above `background_dbfs`, preceded by `lead_s` of background and
// followed by `tail_s`, rendered onto the four mics from a random azimuth. The background is
// one `_background` recording (its recorded part, looped with crossfades) from another random
// azimuth, its RMS at the mics (after the room, if any) set to `background_dbfs`, plus
// generated fan noise at `fan_dbfs` per mic.
// Truth: `loud_onset_sample` on the scaled clean clip (see clip_dataset.hpp) — the detector
// plays no part in it.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/audio/audio_settings.hpp"
#include "core/audio/clip_dataset.hpp"

namespace startle::audio {

struct OnsetEvalOptions {
  std::uint64_t seed = 1;
  double background_dbfs = -60;  // ≈ 60 dB SPL (speech level) for a −26 dBFS@94 dB SPL mic
  double fan_dbfs = -70;
  double min_rise_db = 20, max_rise_db = 40;  // clip peak above the background
  double minutes = 10;                         // of looped background for false alarms (0: none)
  double tolerance_ms = 10;
  double loud_db = 15;   // truth: first 5 ms frame this far above the background is "loud" ...
  double emerge_db = 5;  // ... then back to where the clean sound emerged this far above it
  double truth_gap_ms = 1;  // ... over dips below that level shorter than this
  double rt60_s = 0;
  double lead_s = 3.0, tail_s = 0.5;
  double block_s = 0.01;  // stream block size
  // Which clips (in sorted path order): −1 all, 0 the even-indexed, 1 the odd-indexed ones.
  // Every clip's random draws depend only on (seed, its index), not on the fold.
  int fold = -1;
};

struct OnsetClipResult {
  std::filesystem::path path;
  std::string label;
  double rise_db = 0;         // clip peak above the background
  double truth_s = 0;         // true onset, seconds into the clip
  double attack_ms = 0;       // clean clip: from the true onset to its first loud 5 ms frame
  // How well the clip has one onset: the spread (max − min) of the truth when its two free
  // choices vary around their defaults — emergence level ±1 dB, dip tolerance 0.5–3 ms.
  // A soft or fragmented start moves with them; a clean attack does not.
  double truth_spread_ms = 0;
  bool detected = false;      // a LoudSound from 50 ms before the clip on
  double error_ms = 0;        // detected onset − truth (first LoudSound), if detected
  double level_dbfs = 0;      // detector level of that onset
  // Why an onset is off: the mean level (dB over `background_dbfs`) of the clean clip and of
  // the background recording alone between the detected and the true onset. An early onset
  // with the clip itself above `emerge_db` in between found a quieter start of the same sound
  // that the truth split off at a dip; one with the background louder was fooled by it.
  double clip_db_between = 0, background_db_between = 0;
  bool hit(double tolerance_ms) const { return detected && error_ms >= -tolerance_ms && error_ms <= tolerance_ms; }
};

struct OnsetEvalResult {
  std::vector<OnsetClipResult> clips;
  int false_alarms = 0;      // LoudSounds in the clips' lead-in and in the looped background
  double background_s = 0;   // background audio those false alarms were counted over
  double hit_rate(double tolerance_ms) const;
  double false_alarms_per_10min() const { return background_s > 0 ? false_alarms / (background_s / 600.0) : 0.0; }
};

// Throws AudioError when the clips cannot be read or no background recording is usable.
OnsetEvalResult evaluate_onsets(const std::vector<DatasetClip>& clips, const std::vector<DatasetClip>& backgrounds,
                                const AudioSettings& settings, const OnsetEvalOptions& options);

// The recorded part of a background file (they are padded with digital silence): from the
// first to the last 5 ms frame within 60 dB of the loudest.
std::vector<float> active_part(const std::vector<float>& mono, int sample_rate);

// `mono` repeated to `n` samples from offset `start`, with raised-cosine crossfades at the joins
// (no splice clicks).
std::vector<float> loop_to(const std::vector<float>& mono, std::size_t n, std::size_t start, int sample_rate);

}  // namespace startle::audio
