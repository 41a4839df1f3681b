#include "core/audio/onset_evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <utility>
#include <variant>

#include "core/audio/audio_io.hpp"
#include "core/audio/mic_array_simulator.hpp"
#include "core/audio/watcher_replay.hpp"

namespace startle::audio {
namespace {

std::vector<double> frame_levels(const std::vector<float>& x, std::size_t frame) {
  std::vector<double> l;
  for (std::size_t s = 0; s + frame <= x.size(); s += frame) {
    double p = 0;
    for (std::size_t i = s; i < s + frame; ++i) p += double(x[i]) * x[i];
    l.push_back(10 * std::log10(p / static_cast<double>(frame) + 1e-20));
  }
  return l;
}

void scale_to_dbfs(std::vector<float>& x, double dbfs) {
  const double g = std::pow(10.0, (dbfs - rms_dbfs(x)) / 20.0);
  for (auto& v : x) v = static_cast<float>(v * g);
}

// A room adds its reverberation to the direct sound (≈ +6 dB at RT60 0.4 s): the background
// is set back to its level at the mics, as a sound level meter in the room would read it.
void relevel(AudioClip& four, double dbfs) {
  double p = 0;
  std::size_t n = 0;
  for (const auto& ch : four.channels) {
    for (float v : ch) p += double(v) * v;
    n += ch.size();
  }
  if (n == 0 || p <= 0) return;
  const auto g = static_cast<float>(std::pow(10.0, dbfs / 20.0) / std::sqrt(p / static_cast<double>(n)));
  for (auto& ch : four.channels)
    for (auto& v : ch) v *= g;
}

// Renders a long mono signal in overlapping chunks (the simulator's FFT size is bounded).
AudioClip render_long(const std::vector<float>& mono, int rate, const MicArray& mics, RenderOptions o) {
  const std::size_t chunk = static_cast<std::size_t>(rate) * 30, overlap = 256;
  AudioClip out;
  out.sample_rate = rate;
  out.channels.assign(4, {});
  for (std::size_t s = 0; s < mono.size(); s += chunk) {
    const std::size_t from = s >= overlap ? s - overlap : 0;
    const std::size_t to = std::min(mono.size(), s + chunk);
    std::vector<float> piece(mono.begin() + static_cast<long>(from), mono.begin() + static_cast<long>(to));
    o.seed += 1;
    const AudioClip r = render_from_direction(piece, rate, mics, o);
    for (std::size_t c = 0; c < 4; ++c)
      out.channels[c].insert(out.channels[c].end(), r.channels[c].begin() + static_cast<long>(s - from), r.channels[c].end());
  }
  return out;
}

void add_into(AudioClip& a, const AudioClip& b) {
  for (std::size_t c = 0; c < 4; ++c)
    for (std::size_t i = 0; i < a.frames(); ++i) a.channels[c][i] = std::clamp(a.channels[c][i] + b.channels[c][i], -1.0f, 1.0f);
}

// Mean levels (dBFS) over stream samples [from, to) of the clean clip (which starts at stream
// sample `clip_start`) and of the background's four channels; [from, from + 1 ms) if empty.
std::pair<double, double> levels_between(const std::vector<float>& clip, std::size_t clip_start, const AudioClip& background,
                                         std::size_t from, std::size_t to) {
  to = std::min(std::max(to, from + static_cast<std::size_t>(background.sample_rate / 1000)), background.frames());
  double pc = 0, pb = 0;
  for (std::size_t i = from; i < to; ++i) {
    if (i >= clip_start && i - clip_start < clip.size()) pc += double(clip[i - clip_start]) * clip[i - clip_start];
    for (const auto& ch : background.channels) pb += double(ch[i]) * ch[i] / static_cast<double>(background.channels.size());
  }
  const double n = std::max<double>(1.0, static_cast<double>(to) - static_cast<double>(from));
  return {10 * std::log10(pc / n + 1e-20), 10 * std::log10(pb / n + 1e-20)};
}

void check(const OnsetEvalOptions& o) {
  if (!(o.min_rise_db > 0 && o.max_rise_db >= o.min_rise_db && o.max_rise_db < 120))
    throw AudioError("onset eval: need 0 < min_rise_db ≤ max_rise_db < 120");
  if (!(o.loud_db > o.emerge_db && o.emerge_db >= 0 && o.loud_db < o.min_rise_db))
    throw AudioError("onset eval: need 0 ≤ emerge_db < loud_db < min_rise_db");
  if (!(o.minutes >= 0 && o.minutes <= 600)) throw AudioError("onset eval: minutes must be in [0, 600]");
  if (!(o.truth_gap_ms >= 0 && o.truth_gap_ms <= 50)) throw AudioError("onset eval: truth_gap_ms must be in [0, 50]");
  if (!(o.tolerance_ms > 0)) throw AudioError("onset eval: tolerance must be positive");
  if (!(o.background_dbfs < 0 && o.background_dbfs > -120 && o.fan_dbfs < 0)) throw AudioError("onset eval: bad background level");
  if (!(o.lead_s >= 1.0 && o.lead_s <= 60 && o.tail_s >= 0 && o.tail_s <= 60)) throw AudioError("onset eval: lead_s in [1, 60], tail_s in [0, 60]");
  if (!(o.block_s > 0 && o.block_s <= 0.5)) throw AudioError("onset eval: block_s must be in (0, 0.5]");
  if (o.fold < -1 || o.fold > 1) throw AudioError("onset eval: fold must be −1, 0 or 1");
  if (!(o.rt60_s >= 0 && o.rt60_s <= 2)) throw AudioError("onset eval: rt60 must be in [0, 2] s");
}

}  // namespace

double OnsetEvalResult::hit_rate(double tolerance_ms) const {
  if (clips.empty()) return 0.0;
  const auto hits = std::count_if(clips.begin(), clips.end(), [&](const OnsetClipResult& c) { return c.hit(tolerance_ms); });
  return static_cast<double>(hits) / static_cast<double>(clips.size());
}

std::vector<float> active_part(const std::vector<float>& x, int rate) {
  const auto frame = static_cast<std::size_t>(std::max(1, rate / 200));
  const auto l = frame_levels(x, frame);
  if (l.empty()) return x;
  const double peak = *std::max_element(l.begin(), l.end());
  std::size_t a = 0, b = l.size();
  while (a < l.size() && l[a] < peak - 60) ++a;
  while (b > a && l[b - 1] < peak - 60) --b;
  return std::vector<float>(x.begin() + static_cast<long>(a * frame), x.begin() + static_cast<long>(b * frame));
}

std::vector<float> loop_to(const std::vector<float>& x, std::size_t n, std::size_t start, int rate) {
  if (x.size() < 4) throw AudioError("loop: need at least 4 samples");
  const std::size_t fade = std::min<std::size_t>(x.size() / 4, static_cast<std::size_t>(std::max(1, rate / 50)));
  const std::size_t period = x.size() - fade;
  std::vector<float> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t p = (start + i) % period;
    float v = x[p];
    if (p < fade) {
      const double w = 0.5 - 0.5 * std::cos(std::numbers::pi * (static_cast<double>(p) + 0.5) / static_cast<double>(fade));
      v = static_cast<float>(w * x[p] + (1 - w) * x[period + p]);
    }
    out[i] = v;
  }
  return out;
}

OnsetEvalResult evaluate_onsets(const std::vector<DatasetClip>& clips, const std::vector<DatasetClip>& background_files,
                                const AudioSettings& settings, const OnsetEvalOptions& o) {
  check(o);
  const int rate = settings.watcher.sample_rate;
  std::vector<std::vector<float>> backgrounds;
  for (const auto& b : background_files) {
    auto x = active_part(read_audio_resampled(b.path, rate, true).channels[0], rate);
    if (x.size() < static_cast<std::size_t>(rate / 10)) continue;
    scale_to_dbfs(x, o.background_dbfs);
    backgrounds.push_back(std::move(x));
  }
  if (backgrounds.empty()) throw AudioError("onset eval: no usable background recordings");

  const auto block = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(o.block_s * rate)));
  const auto lead = static_cast<std::size_t>(o.lead_s * rate), tail = static_cast<std::size_t>(o.tail_s * rate);
  const auto frame = static_cast<std::size_t>(std::max(1, rate / 200));
  std::uniform_real_distribution<double> az(-180, 180), rise(o.min_rise_db, o.max_rise_db);
  OnsetEvalResult result;
  for (std::size_t k = 0; k < clips.size(); ++k) {
    if (o.fold >= 0 && static_cast<int>(k % 2) != o.fold) continue;
    std::mt19937_64 rng(o.seed * 1000003ULL + k);
    std::vector<float> x = read_audio_resampled(clips[k].path, rate, true).channels[0];
    const auto levels = frame_levels(x, frame);
    if (levels.empty()) throw AudioError(clips[k].path.string() + ": shorter than 5 ms");
    OnsetClipResult c;
    c.path = clips[k].path;
    c.label = clips[k].label;
    c.rise_db = rise(rng);
    const double peak = *std::max_element(levels.begin(), levels.end());
    const double gain = std::pow(10.0, (o.background_dbfs + c.rise_db - peak) / 20.0);
    for (auto& v : x) v = static_cast<float>(v * gain);
    const std::size_t truth = loud_onset_sample(x, rate, o.background_dbfs, o.loud_db, o.emerge_db, o.truth_gap_ms / 1000.0);
    c.truth_s = static_cast<double>(truth) / rate;
    const std::size_t loud = loud_onset_sample(x, rate, o.background_dbfs, o.loud_db, o.loud_db, 0.0);
    c.attack_ms = 1000.0 * (static_cast<double>(loud) - static_cast<double>(truth)) / rate;
    std::size_t earliest = truth, latest = truth;
    for (const double emerge : {o.emerge_db - 1, o.emerge_db, o.emerge_db + 1})
      for (const double gap_ms : {0.5, 1.0, 2.0, 3.0}) {
        const std::size_t t = loud_onset_sample(x, rate, o.background_dbfs, o.loud_db, std::max(0.0, emerge), gap_ms / 1000.0);
        earliest = std::min(earliest, t);
        latest = std::max(latest, t);
      }
    c.truth_spread_ms = 1000.0 * static_cast<double>(latest - earliest) / rate;

    std::vector<float> mono(lead, 0.0f);
    mono.insert(mono.end(), x.begin(), x.end());
    mono.resize(mono.size() + tail, 0.0f);
    RenderOptions r;
    r.azimuth_deg = az(rng);
    r.rt60_s = o.rt60_s;
    r.noise_dbfs = o.fan_dbfs;
    r.seed = rng();
    AudioClip stream = render_from_direction(mono, rate, settings.mics, r);
    RenderOptions rb;
    rb.azimuth_deg = az(rng);
    rb.rt60_s = o.rt60_s;
    const auto& bg = backgrounds[rng() % backgrounds.size()];
    const std::size_t offset = rng() % bg.size();
    AudioClip background = render_from_direction(loop_to(bg, mono.size(), offset, rate), rate, settings.mics, rb);
    relevel(background, o.background_dbfs);
    add_into(stream, background);

    SoundWatcher watcher(settings.watcher, settings.mics);
    const auto replay = replay_through_watcher(watcher, stream, block);
    const double insert_s = static_cast<double>(lead) / rate;
    for (const auto& ev : replay.events) {
      const auto* l = std::get_if<LoudSound>(&ev.event);
      if (!l) continue;
      if (l->t0_s < insert_s - 0.05) {
        ++result.false_alarms;
        continue;
      }
      if (c.detected) continue;
      c.detected = true;
      c.error_ms = (l->t0_s - insert_s - c.truth_s) * 1000.0;
      c.level_dbfs = l->level_dbfs;
      const auto detected_at = static_cast<std::size_t>(std::clamp(std::lround(l->t0_s * rate), 0L, static_cast<long>(mono.size())));
      const std::size_t true_at = lead + truth;
      const auto [clip_db, background_db] = levels_between(x, lead, background, std::min(detected_at, true_at), std::max(detected_at, true_at));
      c.clip_db_between = clip_db - o.background_dbfs;
      c.background_db_between = background_db - o.background_dbfs;
    }
    result.background_s += insert_s - 0.05;
    result.clips.push_back(std::move(c));
  }

  // The background recordings looped at the same level, `minutes` in all.
  std::mt19937_64 rng(o.seed);
  const double per_bg_s = o.minutes * 60.0 / static_cast<double>(backgrounds.size());
  const auto n = static_cast<std::size_t>(per_bg_s * rate);
  if (n >= block)
    for (const auto& bg : backgrounds) {
      RenderOptions rb;
      rb.azimuth_deg = az(rng);
      rb.rt60_s = o.rt60_s;
      AudioClip stream = render_long(loop_to(bg, n, 0, rate), rate, settings.mics, rb);
      relevel(stream, o.background_dbfs);
      RenderOptions rf;
      rf.noise_dbfs = o.fan_dbfs;
      rf.seed = rng();
      add_into(stream, render_long(std::vector<float>(n, 0.0f), rate, settings.mics, rf));
      SoundWatcher watcher(settings.watcher, settings.mics);
      const auto replay = replay_through_watcher(watcher, stream, block);
      for (const auto& ev : replay.events) result.false_alarms += std::holds_alternative<LoudSound>(ev.event) ? 1 : 0;
      result.background_s += static_cast<double>(n) / rate;
    }
  return result;
}

}  // namespace startle::audio
