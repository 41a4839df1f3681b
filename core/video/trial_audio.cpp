#include "core/video/trial_audio.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/audio/audio_io.hpp"
#include "core/pipeline/scenario.hpp"
#include "core/robot/espeak.hpp"

namespace startle::video {
namespace fs = std::filesystem;

std::size_t onset_sample(const std::vector<float>& mono, int sample_rate) {
  const std::size_t win = std::max<std::size_t>(1, static_cast<std::size_t>(sample_rate / 200));
  std::vector<double> energy;
  for (std::size_t i = 0; i < mono.size(); i += win) {
    double e = 0;
    for (std::size_t k = i; k < std::min(mono.size(), i + win); ++k) e += double(mono[k]) * mono[k];
    energy.push_back(e);
  }
  const double peak = energy.empty() ? 0 : *std::max_element(energy.begin(), energy.end());
  if (peak <= 0) return 0;
  for (std::size_t w = 0; w < energy.size(); ++w)
    if (energy[w] >= 0.01 * peak) return w * win;  // -20 dB in amplitude
  return 0;
}

namespace {

std::optional<AudioCue> scenario_cue(const TrialTimeline& tl, const std::vector<fs::path>& dirs, std::string& origin) {
  if (tl.scenario.empty()) return std::nullopt;
  std::vector<fs::path> candidates;
  for (const auto& dir : dirs) {
    candidates.push_back(dir);
    if (store::is_safe_name(tl.scenario)) candidates.push_back(dir / tl.scenario);  // uploaded: <dir>/<name>/scenario.json
  }
  for (const auto& dir : candidates) {
    std::error_code ec;
    if (dir.empty() || !fs::is_directory(dir, ec)) continue;
    try {
      const auto s = pipeline::find_scenario(dir, tl.scenario);
      auto clip = audio::read_audio(s.sound_file);
      audio::AudioClip mono;
      mono.sample_rate = clip.sample_rate;
      mono.channels = {clip.mono()};
      auto& x = mono.channels.front();
      const auto max_frames = static_cast<std::size_t>(s.max_seconds * mono.sample_rate);
      if (x.size() > max_frames) x.resize(max_frames);
      const double onset = static_cast<double>(onset_sample(x, mono.sample_rate)) / mono.sample_rate;
      origin = "scenario " + s.sound_file.string();
      return AudioCue{std::move(mono), -onset, static_cast<float>(std::pow(10.0, s.gain_db / 20.0))};
    } catch (const std::exception& e) {
      spdlog::debug("video: scenario '{}' not usable from {}: {}", tl.scenario, dir.string(), e.what());
    }
  }
  return std::nullopt;
}

}  // namespace

TrialAudio trial_audio(const TrialTimeline& tl, const std::vector<fs::path>& scenario_dirs, const fs::path& tmp_dir) {
  TrialAudio out;
  if (!tl.clip_wav.empty()) {
    try {
      out.cues.push_back({audio::read_audio(tl.clip_wav), tl.clip_start_t, 1.0f});
      out.sound_origin = "captured clip";
    } catch (const std::exception& e) {
      spdlog::warn("video: trial {}: stored clip unreadable ({}); trying the scenario's sound", tl.id, e.what());
    }
  }
  if (out.sound_origin.empty())
    if (auto cue = scenario_cue(tl, scenario_dirs, out.sound_origin)) out.cues.push_back(std::move(*cue));
  if (out.sound_origin.empty()) spdlog::warn("video: trial {}: no triggering sound available (no clip, no scenario)", tl.id);

  if (tl.speech_start_t >= 0) {
    fs::path wav = tl.speech_wav;
    if (!wav.empty()) out.speech_origin = "stored speech";
    else if (!tl.speech_text.empty()) {
      try {
        wav = tmp_dir / (tl.id + "-speech.wav");
        robot::render_speech(tl.speech_text, wav);
        out.speech_origin = "espeak";
      } catch (const std::exception& e) {
        spdlog::warn("video: trial {}: cannot render the sentence: {}", tl.id, e.what());
        wav.clear();
      }
    }
    if (!wav.empty()) {
      try {
        out.cues.push_back({audio::read_audio(wav), tl.speech_start_t, 1.0f});
      } catch (const std::exception& e) {
        spdlog::warn("video: trial {}: speech WAV unreadable: {}", tl.id, e.what());
        out.speech_origin.clear();
      }
    }
  }
  return out;
}

}  // namespace startle::video
