// Direction of arrival of a sound from the four head microphones: GCC-PHAT on all six pairs,
// accumulated over short frames just after the onset, then an SRP-PHAT search over azimuth
// and a coarse elevation grid using the array geometry.
//
// Front/back: NAO's array is two crossed pairs (front–rear along x, left–right along y), so
// azimuth is unambiguous over 360° in principle; only the elevation sign is weakly observed
// (the mics differ by a few cm in height). Near ±90° the front–rear TDOA is close to zero and
// noise or reflections can flip its sign, which shows up as a front/back mirror error
// (θ ↔ 180° − θ). The SRP search covers the full circle, so no side is preferred; the
// confidence drops when the mirrored direction scores almost as high.
#pragma once
#include <array>
#include <cstddef>
#include <vector>

#include "core/audio/audio_clip.hpp"
#include "core/audio/mic_array.hpp"

namespace startle::audio {

struct DoaConfig {
  int frame = 512;                   // samples per cross-spectrum frame (at 16 kHz: 32 ms)
  int hop = 128;
  double window_s = 0.15;            // analysed after the onset
  double pre_onset_s = 0.005;        // and this much before it (the onset is only ms-accurate)
  double noise_window_s = 0.3;       // before the onset: noise spectrum for the SNR weights
  double onset_decay_s = 0.05;       // frame weight e^{−Δt/decay}: the direct sound comes first
  double fmin_hz = 200, fmax_hz = 7500;
  double azimuth_step_deg = 1.0;
  std::vector<double> elevations_deg = {-20, 0, 20, 40, 60};
  int interp = 8;                    // GCC upsampling
  double speed_of_sound = kSpeedOfSound;
};

struct DoaResult {
  double azimuth_deg = 0;    // head frame, (−180, 180], 0 = front, positive = left
  double elevation_deg = 0;
  double confidence = 0;     // 0..1: mean pair coherence at the peak × peak sharpness
  double front_back_margin = 0;  // SRP(peak) − SRP(mirror) normalised, ≥ 0
  std::array<double, 6> pair_delays_s{};  // the TDOAs the chosen direction implies
};

class Doa {
 public:
  Doa(const MicArray& mics, int sample_rate, const DoaConfig& config = {});

  // Direction of the sound starting at `onset_frame` in a ≥ 4-channel clip (front, rear, left,
  // right). Uses what is available of the window; throws AudioError if the clip is not 4
  // channels at this rate or the window holds less than one frame.
  DoaResult estimate(const AudioClip& clip, std::size_t onset_frame) const;
  // Same, with the analysed span given explicitly (samples [begin, end)) and frame weights
  // decaying from `onset_frame`.
  DoaResult estimate_span(const AudioClip& clip, std::size_t begin, std::size_t end, std::size_t onset_frame) const;

  const DoaConfig& config() const { return config_; }
  static constexpr std::array<std::array<int, 2>, 6> kPairs{{{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}}};

 private:
  MicArray mics_;
  int sample_rate_;
  DoaConfig config_;
  int max_lag_;  // samples
  struct Candidate {
    double azimuth_deg, elevation_deg;
    std::array<double, 6> lag;  // in upsampled-lag units, relative to the correlation centre
  };
  std::vector<Candidate> grid_;
};

}  // namespace startle::audio
