#include "core/audio/onset_detector.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/audio/audio_error.hpp"

namespace startle::audio {
namespace {

// A plateau at most this loud (percentile of the floor history's frame powers) is one the
// background reaches on its own, e.g. a syllable of speech.
constexpr double kBackgroundBurstPercentile = 0.99;
constexpr double kPlateauS = 0.01;  // the plateau's level is measured over its first 10 ms

void check(const OnsetConfig& c) {
  if (c.sample_rate <= 0 || c.sample_rate > 384000) throw AudioError("onset: bad sample rate");
  if (!(c.frame_s >= 0.001 && c.frame_s <= 0.05)) throw AudioError("onset: frame_s must be in [1, 50] ms");
  if (!(c.rise_window_s >= c.frame_s && c.rise_window_s <= 1.0)) throw AudioError("onset: rise_window_s must be in [frame_s, 1 s]");
  if (!(c.rise_db > 0 && c.rise_db < 100)) throw AudioError("onset: rise_db must be in (0, 100)");
  if (!(c.threshold_dbfs <= 0 && c.threshold_dbfs > -150)) throw AudioError("onset: threshold_dbfs must be in (−150, 0]");
  if (!(c.refractory_s >= 0 && c.refractory_s <= 60)) throw AudioError("onset: refractory_s must be in [0, 60]");
  if (!(c.floor_window_s >= 0.1 && c.floor_window_s <= 60)) throw AudioError("onset: floor_window_s must be in [0.1, 60]");
  if (!(c.floor_percentile >= 0 && c.floor_percentile <= 1)) throw AudioError("onset: floor_percentile must be in [0, 1]");
  if (!(c.emerge_db >= 0 && c.emerge_db <= 120)) throw AudioError("onset: emerge_db must be in [0, 120]");
  if (!(c.refine_window_s >= c.frame_s && c.refine_window_s <= 1.0)) throw AudioError("onset: refine_window_s must be in [frame_s, 1 s]");
}

double to_db(double power) { return 10.0 * std::log10(power + 1e-20); }

}  // namespace

OnsetConfig apply_sensitivity(OnsetConfig c, double s) {
  if (!(s >= 0 && s <= 1)) throw AudioError("sensitivity must be in [0, 1], got " + std::to_string(s));
  c.threshold_dbfs = -25.0 - 40.0 * s;
  c.rise_db = 16.0 - 12.0 * s;
  return c;
}

OnsetDetector::OnsetDetector(const OnsetConfig& config) { set_config(config); }

void OnsetDetector::set_config(const OnsetConfig& config) {
  check(config);
  const auto new_len = static_cast<std::size_t>(std::lround(config.frame_s * config.sample_rate));
  if (new_len != frame_len_ || config.sample_rate != config_.sample_rate) {
    config_ = config;
    frame_len_ = std::max<std::size_t>(1, new_len);
    reset();
  }
  config_ = config;
}

void OnsetDetector::reset() {
  seen_ = 0;
  partial_.clear();
  recent_.clear();
  recent_levels_.clear();
  floor_levels_.clear();
  floor_powers_.clear();
  floor_power_sum_ = 0;
  frames_since_resum_ = 0;
  refractory_until_ = 0;
  have_triggered_ = false;
}

double OnsetDetector::noise_floor_dbfs() const {
  if (floor_levels_.empty()) return -120.0;
  std::vector<double> v(floor_levels_.begin(), floor_levels_.end());
  const auto k = static_cast<std::size_t>(config_.floor_percentile * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

std::vector<Onset> OnsetDetector::push(const float* samples, std::size_t count) {
  if (count > 0 && samples == nullptr) throw AudioError("onset: null sample buffer");
  found_.clear();
  for (std::size_t i = 0; i < count; ++i) {
    const float v = samples[i];
    partial_.push_back(std::isfinite(v) ? v : 0.0f);
    if (partial_.size() == frame_len_) process_frame();
  }
  return found_;
}

double OnsetDetector::mean_floor_power() const {
  if (floor_powers_.empty()) return 0.0;
  return std::max(0.0, floor_power_sum_) / static_cast<double>(floor_powers_.size());
}

// The onset is the change point of the 1 ms power envelope against the emergence level E:
// the t maximising S(t) = Σ_{n=t}^{end} clamp(10·log10(env[n] / E), ±6 dB). Walking back over
// the sound adds evidence, over background it removes it, so one noisy sample on either side
// of E moves the answer by a sample, not by the length of the run (as a first-crossing
// search would).
std::size_t OnsetDetector::refine(double background_power) const {
  const std::vector<float> buf(recent_.begin(), recent_.end());
  const auto half = static_cast<long>(std::max(1, config_.sample_rate / 2000));
  const auto n = static_cast<long>(buf.size());
  std::vector<double> cum(buf.size() + 1, 0.0);
  for (std::size_t i = 0; i < buf.size(); ++i) cum[i + 1] = cum[i] + double(buf[i]) * buf[i];
  // The sound is E above the background when the mix is background·(1 + 10^(emerge/10)).
  const double emerge = std::max(background_power, 1e-14) * (1.0 + std::pow(10.0, config_.emerge_db / 10.0));
  const auto search = std::min(n, static_cast<long>(std::lround(config_.refine_window_s * config_.sample_rate)) + static_cast<long>(frame_len_));
  double s = 0, best = -1e300;
  long best_t = n - 1;
  for (long i = n - 1; i >= n - search; --i) {
    const long a = std::max(0L, i - half), b = std::min(n, i + half + 1);
    const double env = (cum[static_cast<std::size_t>(b)] - cum[static_cast<std::size_t>(a)]) / static_cast<double>(b - a);
    s += std::clamp(10.0 * std::log10(env / emerge + 1e-30), -6.0, 6.0);
    if (s > best) best = s, best_t = i;
  }
  return static_cast<std::size_t>(best_t);
}

std::size_t OnsetDetector::jump_from_plateau(std::size_t start, double floor_power) const {
  const auto w = static_cast<std::size_t>(std::lround(kPlateauS * config_.sample_rate));
  if (floor_powers_.empty() || start + w >= recent_.size()) return 0;
  double plateau = 0;
  for (std::size_t i = start; i < start + w; ++i) plateau += double(recent_[i]) * recent_[i];
  plateau /= static_cast<double>(w);
  std::vector<double> history(floor_powers_.begin(), floor_powers_.end());
  const auto k = static_cast<std::size_t>(kBackgroundBurstPercentile * static_cast<double>(history.size() - 1));
  std::nth_element(history.begin(), history.begin() + static_cast<long>(k), history.end());
  if (plateau > history[k]) return 0;
  // Emergence over the plateau: what the background's emergence level adds on top of it.
  const double k_emerge = std::pow(10.0, config_.emerge_db / 10.0);
  const std::size_t jump = refine((plateau + k_emerge * floor_power) / (1.0 + k_emerge));
  return jump > start + w / 2 ? jump : 0;
}

void OnsetDetector::process_frame() {
  double p = 0;
  for (float v : partial_) p += double(v) * v;
  p /= static_cast<double>(frame_len_);
  const double level = to_db(p);
  const std::size_t frame_start = seen_;
  for (float v : partial_) recent_.push_back(v);
  seen_ += frame_len_;
  partial_.clear();
  const auto rise_frames = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(config_.rise_window_s / config_.frame_s)));
  const std::size_t keep = static_cast<std::size_t>(std::lround(config_.refine_window_s * config_.sample_rate)) + 2 * frame_len_;
  while (recent_.size() > keep) recent_.pop_front();

  const double floor = noise_floor_dbfs();
  // The background power the sound is measured against: the mean frame power (what an RMS
  // level meter calls the background), capped 6 dB above the low percentile so that a slow,
  // loud sound that has crept into the history does not become the reference.
  const double floor_power = std::min(mean_floor_power(), std::pow(10.0, (floor + 6.0) / 10.0));
  const bool in_refractory = have_triggered_ && frame_start < refractory_until_;
  double quietest = level;
  for (double l : recent_levels_) quietest = std::min(quietest, l);
  // The sound's own level: what the frame adds to the background.
  const double sound_level = to_db(std::max(0.0, p - floor_power));
  const bool loud = sound_level >= config_.threshold_dbfs;
  // A frame triggers only once the sound has emerged emerge_db above the floor as well: the
  // refined onset is where it emerged that far, so a sound that never does has no onset.
  const bool above_floor = level - to_db(floor_power) >= std::max(config_.rise_db, config_.emerge_db);
  // Sudden: the level rose rise_db within the rise window — counted from the sample where the
  // sound emerged from the floor, or (a jump from a steady level above the floor, e.g. over a
  // murmur) above the quietest frame of the window.
  if (!in_refractory && loud && above_floor && !recent_levels_.empty()) {
    const std::size_t buf_origin = seen_ - recent_.size();
    const auto window = static_cast<std::size_t>(std::lround(config_.rise_window_s * config_.sample_rate));
    std::size_t start = buf_origin + refine(floor_power);
    bool sudden = frame_start <= start + window;
    const bool from_floor = sudden;
    if (!sudden && level - quietest >= config_.rise_db) {
      // Where the sound left the level it jumped from.
      start = buf_origin + refine(std::max(floor_power, std::pow(10.0, quietest / 10.0)));
      sudden = true;
    }
    if (sudden) {
      const std::size_t jump = from_floor ? jump_from_plateau(start - buf_origin, floor_power) : 0;
      found_.push_back({.sample = start, .trigger_sample = seen_, .jump_sample = jump > 0 ? buf_origin + jump : 0, .level_dbfs = level, .floor_dbfs = floor});
      have_triggered_ = true;
      refractory_until_ = start + static_cast<std::size_t>(config_.refractory_s * config_.sample_rate);
    }
  }

  recent_levels_.push_back(level);
  while (recent_levels_.size() > rise_frames) recent_levels_.pop_front();
  // The floor is frozen during events so a long loud sound does not become "background".
  if (!(have_triggered_ && frame_start < refractory_until_)) {
    floor_levels_.push_back(level);
    floor_powers_.push_back(p);
    floor_power_sum_ += p;
    const auto max_frames = static_cast<std::size_t>(config_.floor_window_s / config_.frame_s);
    while (floor_levels_.size() > max_frames) {
      floor_levels_.pop_front();
      floor_power_sum_ -= floor_powers_.front();
      floor_powers_.pop_front();
    }
    // Re-sum now and then so rounding in the running sum cannot accumulate.
    if (++frames_since_resum_ >= 4096) {
      floor_power_sum_ = 0;
      for (double q : floor_powers_) floor_power_sum_ += q;
      frames_since_resum_ = 0;
    }
  }
}

}  // namespace startle::audio
