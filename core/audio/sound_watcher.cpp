#include "core/audio/sound_watcher.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace startle::audio {
namespace {

DoaConfig with_window(DoaConfig c, double window_s) {
  c.window_s = window_s;
  return c;
}

// Two confident directions further apart than this are two sources (the early DOA's median
// error is ≈ 2°, its p90 ≈ 20° with the unconfident estimates included).
constexpr double kAnotherSourceDeg = 20.0;
constexpr double kConfidentDoa = 0.6;
// While the early direction's front/back is ambiguous it is found again on this much more audio
// each time: fine enough to turn as soon as the click that tells front from back is in.
constexpr double kEarlyRetryStep_s = 0.005;

// Audio the DOA needs before an onset: its noise window, its pre-onset margin and 50 ms slack.
double doa_back_s(const WatcherConfig& c) { return c.doa.noise_window_s + c.doa.pre_onset_s + 0.05; }
std::size_t doa_back_frames(const WatcherConfig& c) { return static_cast<std::size_t>(doa_back_s(c) * c.sample_rate); }
std::size_t early_frames(const WatcherConfig& c) { return static_cast<std::size_t>(c.doa_early_window_s * c.sample_rate); }

OnsetConfig onset_for(const WatcherConfig& c) {
  OnsetConfig o = c.onset;
  o.sample_rate = c.sample_rate;
  return apply_sensitivity(o, c.sensitivity);
}

}  // namespace

SoundWatcher::SoundWatcher(const WatcherConfig& config, const MicArray& mics)
    : config_(config),
      mics_(mics),
      detector_(onset_for(config)),
      early_doa_(mics, config.sample_rate, with_window(config.doa, config.doa_early_window_s)),
      longer_early_doa_(mics, config.sample_rate, with_window(config.doa, config.doa_early_max_window_s)),
      full_doa_(mics, config.sample_rate, config.doa) {
  if (!(config.pre_roll_s >= 0.3 && config.pre_roll_s <= 10)) throw AudioError("watcher: pre_roll_s must be in [0.3, 10]");
  if (!(config.post_onset_s >= 0.1 && config.post_onset_s <= 30)) throw AudioError("watcher: post_onset_s must be in [0.1, 30]");
  if (!(config.doa_early_window_s >= 0.005 && config.doa_early_window_s <= config.post_onset_s))
    throw AudioError("watcher: doa_early_window_s must be in [5 ms, post_onset_s]");
  if (!(config.doa_early_max_window_s >= config.doa_early_window_s && config.doa_early_max_window_s <= config.post_onset_s))
    throw AudioError("watcher: doa_early_max_window_s must be in [doa_early_window_s, post_onset_s]");
  if (!(config.doa_early_min_front_back >= 0 && config.doa_early_min_front_back <= 1))
    throw AudioError("watcher: doa_early_min_front_back must be in [0, 1]");
  if (!(config.max_gap_s > 0)) throw AudioError("watcher: max_gap_s must be positive");
  for (std::size_t i = 0; i < config.early_clips_s.size(); ++i) {
    const double t = config.early_clips_s[i];
    if (!(t > 0 && t <= 30)) throw AudioError("watcher: early_clips_s[" + std::to_string(i) + "] must be in (0, 30]");
    if (i > 0 && !(t > config.early_clips_s[i - 1])) throw AudioError("watcher: early_clips_s must increase");
  }
  const double back = std::max(config.pre_roll_s, doa_back_s(config));
  const double fwd = std::max({config.post_onset_s, config.doa.window_s, config.doa_early_max_window_s});  // max window >= early window
  capacity_ = static_cast<std::size_t>((back + fwd + 0.5) * config.sample_rate);
  if (config.suppressor.enabled) suppressor_.emplace(config.sample_rate, 4, config.suppressor);
  else check_suppressor_config(config.sample_rate, config.suppressor);
}

void SoundWatcher::set_sensitivity(double s) {
  WatcherConfig c = config_;
  c.sensitivity = s;
  detector_.set_config(onset_for(c));  // validates s
  config_.sensitivity = s;
}

void SoundWatcher::reset() {
  detector_.reset();
  for (auto& r : ring_) r.clear();
  ring_start_ = 0;
  total_ = 0;
  received_ = 0;
  started_ = false;
  if (suppressor_) suppressor_->reset();
  pending_.clear();
}

AudioClip SoundWatcher::extract(std::size_t begin, std::size_t end) const {
  begin = std::max(begin, ring_start_);
  end = std::min(end, total_);
  AudioClip c;
  c.sample_rate = config_.sample_rate;
  for (const auto& r : ring_) {
    const auto b = r.begin() + static_cast<long>(begin - ring_start_);
    const auto e = r.begin() + static_cast<long>(end - ring_start_);
    c.channels.emplace_back(b, e);
  }
  return c;
}

bool SoundWatcher::plateau_is_another_source(const Onset& onset) const {
  const std::size_t doa_back = doa_back_frames(config_), early = early_frames(config_);
  const std::size_t from = std::max(onset.sample > doa_back ? onset.sample - doa_back : 0, ring_start_);
  if (onset.sample < from) return false;
  const AudioClip span = extract(from, onset.jump_sample + early);
  const std::size_t plateau = onset.sample - from, jump = onset.jump_sample - from;
  try {
    const DoaResult before = early_doa_.estimate_span(span, plateau, jump, plateau);
    const DoaResult after = early_doa_.estimate_span(span, jump, jump + early, jump);
    return before.confidence >= kConfidentDoa && after.confidence >= kConfidentDoa &&
           azimuth_error_deg(before.azimuth_deg, after.azimuth_deg) > kAnotherSourceDeg;
  } catch (const AudioError&) {
    return false;  // too short to localise: keep the earlier start
  }
}

RefinedDirection SoundWatcher::refined_direction(double t0_s, std::size_t onset_sample) const {
  const std::size_t doa_back = doa_back_frames(config_);
  const auto full_win = static_cast<std::size_t>(config_.doa.window_s * config_.sample_rate);
  const std::size_t from = std::max(onset_sample > doa_back ? onset_sample - doa_back : 0, ring_start_);
  RefinedDirection r;
  r.t0_s = t0_s;
  if (onset_sample < from) return r;  // the onset has left the ring: nothing to localise on
  try {
    const DoaResult d = full_doa_.estimate(extract(from, onset_sample + full_win), onset_sample - from);
    r.azimuth_deg = d.azimuth_deg;
    r.elevation_deg = d.elevation_deg;
    r.confidence = d.confidence;
  } catch (const AudioError&) {
    r.confidence = 0;  // too little audio to localise
  }
  return r;
}

std::vector<WatcherEvent> SoundWatcher::push(double block_start_time_s, const AudioClip& block) {
  if (block.channel_count() != 4) throw AudioError("watcher: need 4-channel blocks, got " + std::to_string(block.channel_count()));
  check_clip(block, "watcher block");
  if (block.sample_rate != config_.sample_rate)
    throw AudioError("watcher: block rate " + std::to_string(block.sample_rate) + " != " + std::to_string(config_.sample_rate));
  if (!std::isfinite(block_start_time_s)) throw AudioError("watcher: non-finite block timestamp");
  std::vector<WatcherEvent> events;
  if (block.frames() == 0) return events;
  if (started_) {
    const double expected = time_of(received_);
    if (std::abs(block_start_time_s - expected) > config_.max_gap_s) reset();  // dropped or reordered audio
  }
  if (!started_) {
    started_ = true;
    origin_time_s_ = block_start_time_s;
  }
  received_ += block.frames();
  if (suppressor_) {
    // Sample k out is sample k in, only later: the stream's clock (time_of) is unchanged.
    const AudioClip clean = suppressor_->push(block);
    if (clean.frames() == 0) return events;
    return process(clean);
  }
  return process(block);
}

std::vector<WatcherEvent> SoundWatcher::process(const AudioClip& block) {
  std::vector<WatcherEvent> events;
  for (std::size_t m = 0; m < 4; ++m)
    for (float v : block.channels[m]) ring_[m].push_back(std::isfinite(v) ? v : 0.0f);
  // The detector sees the per-sample RMS over the mics, not the averaged signal: averaging
  // channels that differ by sub-ms delays cancels the high frequencies of clicks and claps.
  std::vector<float> mix(block.frames());
  for (std::size_t i = 0; i < mix.size(); ++i) {
    double p = 0;
    for (const auto& ch : block.channels) p += double(ch[i]) * ch[i];
    mix[i] = static_cast<float>(std::sqrt(p / 4.0));
  }
  total_ += block.frames();
  for (const Onset& o : detector_.push(mix)) {
    Pending p;
    p.onset = o;
    pending_.push_back(p);
  }

  const std::size_t early = early_frames(config_);
  const auto early_max = static_cast<std::size_t>(config_.doa_early_max_window_s * config_.sample_rate);
  const auto early_step = std::max<std::size_t>(1, static_cast<std::size_t>(kEarlyRetryStep_s * config_.sample_rate));
  const auto post = static_cast<std::size_t>(config_.post_onset_s * config_.sample_rate);
  const auto pre = static_cast<std::size_t>(config_.pre_roll_s * config_.sample_rate);
  const std::size_t doa_back = doa_back_frames(config_);
  const auto full_win = static_cast<std::size_t>(config_.doa.window_s * config_.sample_rate);
  for (auto& p : pending_) {
    if (!p.announced && p.onset.jump_sample > p.onset.sample) {
      if (total_ < p.onset.jump_sample + early) continue;  // both directions need their audio
      if (plateau_is_another_source(p.onset)) p.onset.sample = p.onset.jump_sample;
      p.onset.jump_sample = 0;
    }
    const std::size_t s0 = p.onset.sample;
    // First on exactly the early window; while that direction's front/back is ambiguous, again on
    // every kEarlyRetryStep_s more of audio, up to the longer window. The ends are fixed relative to
    // the onset, not to the blocks the audio happens to arrive in, so the robot's first turn does
    // not depend on how the sound lines up with the block clock or on how late a block is handled.
    const std::size_t longest = s0 + early_max;  // the constructor checked early_max >= early
    while (!p.announced) {
      const std::size_t end = p.early_end == 0 ? s0 + early : std::min(p.early_end + early_step, longest);
      if (end > total_) break;  // not here yet
      p.early_end = end;
      const bool first = end == s0 + early;
      const std::size_t from = s0 > doa_back ? s0 - doa_back : 0;
      LoudSound e;
      e.t0_s = time_of(s0);
      e.level_dbfs = p.onset.level_dbfs;
      double front_back = 1;
      try {
        const Doa& doa = first ? early_doa_ : longer_early_doa_;
        const DoaResult d = doa.estimate(extract(from, end), s0 - std::max(from, ring_start_));
        e.azimuth_deg = d.azimuth_deg;
        e.elevation_deg = d.elevation_deg;
        e.confidence = d.confidence;
        front_back = d.front_back_margin;
      } catch (const AudioError&) {
        e.confidence = 0;  // too little audio to localise: still a loud sound
      }
      if (front_back >= config_.doa_early_min_front_back || end >= longest) {
        events.emplace_back(e);
        p.announced = true;
        p.sound = e;
      }
    }
    if (p.announced && !p.refined && total_ >= s0 + full_win) {
      p.refined = refined_direction(p.sound.t0_s, s0);
      events.emplace_back(*p.refined);
    }
    while (p.announced && p.early_clips_sent < config_.early_clips_s.size()) {
      const auto after = static_cast<std::size_t>(config_.early_clips_s[p.early_clips_sent] * config_.sample_rate);
      if (after >= post || total_ < s0 + after) break;  // the full clip covers it / not yet here
      // An early clip keeps the announced direction: the refined DOA comes with the full clip.
      const std::size_t begin = std::max(s0 > pre ? s0 - pre : 0, ring_start_);
      CapturedClip c;
      c.t0_s = p.sound.t0_s;
      c.clip_start_s = time_of(begin);
      c.clip = extract(begin, s0 + after);
      c.azimuth_deg = p.sound.azimuth_deg;
      c.elevation_deg = p.sound.elevation_deg;
      c.confidence = p.sound.confidence;
      c.early = true;
      events.emplace_back(std::move(c));
      ++p.early_clips_sent;
    }
  }
  while (!pending_.empty() && pending_.front().announced && total_ >= pending_.front().onset.sample + post) {
    const std::size_t s0 = pending_.front().onset.sample;
    const std::size_t begin = std::max(s0 > pre ? s0 - pre : 0, ring_start_);
    CapturedClip c;
    c.t0_s = time_of(s0);
    c.clip_start_s = time_of(begin);
    c.clip = extract(begin, s0 + post);
    // post_onset_s ≥ doa.window_s, so the refined direction went out before this clip.
    const RefinedDirection d = pending_.front().refined ? *pending_.front().refined : refined_direction(c.t0_s, s0);
    c.azimuth_deg = d.azimuth_deg;
    c.elevation_deg = d.elevation_deg;
    c.confidence = d.confidence;
    events.emplace_back(std::move(c));
    pending_.pop_front();
  }
  // Keep only what a pending event or the next pre-roll can still need.
  const std::size_t keep = capacity_;
  std::size_t drop_to = total_ > keep ? total_ - keep : 0;
  if (!pending_.empty()) drop_to = std::min(drop_to, pending_.front().onset.sample > std::max(pre, doa_back) ? pending_.front().onset.sample - std::max(pre, doa_back) : 0);
  if (drop_to > ring_start_) {
    const std::size_t n = drop_to - ring_start_;
    for (auto& r : ring_) r.erase(r.begin(), r.begin() + static_cast<long>(n));
    ring_start_ = drop_to;
  }
  return events;
}

}  // namespace startle::audio
