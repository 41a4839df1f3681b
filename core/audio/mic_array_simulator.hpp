// Renders a mono sound arriving from a direction onto the microphone array: fractional
// propagation delays, 1/r level, optional shoebox-room reverberation (image-source method)
// and additive background noise. Used by tests, the DOA/onset evaluations and SimRobot.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/audio/audio_clip.hpp"
#include "core/audio/mic_array.hpp"

namespace startle::audio {

// The room for reverberation. The head frame is axis-aligned with the room (robot faces +x).
struct RoomOptions {
  Eigen::Vector3d size{7.0, 6.0, 3.0};            // m
  Eigen::Vector3d array_position{3.5, 3.0, 1.0};  // head-frame origin in the room, m
};

struct RenderOptions {
  double azimuth_deg = 0;  // head frame: 0 = front, positive = left
  double elevation_deg = 0;
  double distance_m = 2.0;  // from the head-frame origin
  double rt60_s = 0;        // 0: free field (anechoic); > 0: shoebox room with this Sabine RT60
  double snr_db = std::numeric_limits<double>::infinity();  // signal (active frames) to noise, per mic
  std::uint64_t seed = 1;
  // Background: a recorded mono clip at the same rate (looped, independent offset per mic);
  // nullptr with a finite snr_db/noise_dbfs: generated fan noise.
  const std::vector<float>* noise = nullptr;
  // If finite: noise RMS in dBFS, independent of the signal (overrides snr_db).
  double noise_dbfs = std::numeric_limits<double>::quiet_NaN();
  double gain_db = 0;  // level of the direct sound at the head-frame origin relative to the input
  // false: time zero of the output is the direct sound's arrival at the origin (so onsets line
  // up with the input); true: the output includes the propagation time distance/c.
  bool keep_propagation_delay = false;
  double speed_of_sound = kSpeedOfSound;
  RoomOptions room;
};

// Times from a point (head frame, m) to each microphone, s.
std::array<double, 4> arrival_delays_s(const MicArray& mics, const Eigen::Vector3d& source, double speed_of_sound = kSpeedOfSound);

// Four channels (front, rear, left, right), same length and rate as the input.
// Throws AudioError on empty/non-finite input, bad options or a source outside the room.
AudioClip render_from_direction(const std::vector<float>& mono, int sample_rate, const MicArray& mics, const RenderOptions& options);

// Broadband fan-like noise (pink-ish spectrum plus a weak hum with harmonics), unit RMS.
std::vector<float> generate_fan_noise(std::size_t frames, int sample_rate, std::uint64_t seed);

// RMS level of a signal in dBFS (full-scale square wave = 0 dBFS); −200 for silence.
double rms_dbfs(const std::vector<float>& signal);

}  // namespace startle::audio
