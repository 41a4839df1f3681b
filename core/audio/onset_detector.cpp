#include "core/audio/onset_detector.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/audio/audio_error.hpp"

namespace startle::audio {
namespace {

void check(const OnsetConfig& c) {
  if (c.sample_rate <= 0 || c.sample_rate > 384000) throw AudioError("onset: bad sample rate");
  if (!(c.frame_s >= 0.001 && c.frame_s <= 0.05)) throw AudioError("onset: frame_s must be in [1, 50] ms");
  if (!(c.rise_window_s >= c.frame_s && c.rise_window_s <= 1.0)) throw AudioError("onset: rise_window_s must be in [frame_s, 1 s]");
  if (!(c.rise_db > 0 && c.rise_db < 100)) throw AudioError("onset: rise_db must be in (0, 100)");
  if (!(c.threshold_dbfs <= 0 && c.threshold_dbfs > -150)) throw AudioError("onset: threshold_dbfs must be in (−150, 0]");
  if (!(c.refractory_s >= 0 && c.refractory_s <= 60)) throw AudioError("onset: refractory_s must be in [0, 60]");
  if (!(c.floor_window_s >= 0.1 && c.floor_window_s <= 60)) throw AudioError("onset: floor_window_s must be in [0.1, 60]");
  if (!(c.floor_percentile >= 0 && c.floor_percentile <= 1)) throw AudioError("onset: floor_percentile must be in [0, 1]");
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

void OnsetDetector::process_frame() {
  double p = 0;
  for (float v : partial_) p += double(v) * v;
  const double level = to_db(p / static_cast<double>(frame_len_));
  const std::size_t frame_start = seen_;
  for (float v : partial_) recent_.push_back(v);
  seen_ += frame_len_;
  partial_.clear();
  const auto rise_frames = static_cast<std::size_t>(std::ceil(config_.rise_window_s / config_.frame_s));
  const std::size_t keep = (rise_frames + 2) * frame_len_;
  while (recent_.size() > keep) recent_.pop_front();

  const double floor = noise_floor_dbfs();
  const bool in_refractory = have_triggered_ && frame_start < refractory_until_;
  double quietest = level;
  for (double l : recent_levels_) quietest = std::min(quietest, l);
  const bool loud = level >= config_.threshold_dbfs;
  const bool above_floor = level - floor >= config_.rise_db;
  const bool sudden = !recent_levels_.empty() && level - quietest >= config_.rise_db;

  if (!in_refractory && loud && above_floor && sudden) {
    // Refine on a centred 1 ms power envelope: the onset is the start of the run of samples,
    // ending at this frame's loudest point, that stays ≥ 6 dB above the typical background.
    const std::vector<float> buf(recent_.begin(), recent_.end());
    const auto half = static_cast<long>(std::max(1, config_.sample_rate / 2000));
    std::vector<double> env(buf.size());
    std::vector<double> cum(buf.size() + 1, 0.0);
    for (std::size_t i = 0; i < buf.size(); ++i) cum[i + 1] = cum[i] + double(buf[i]) * buf[i];
    for (long i = 0; i < static_cast<long>(buf.size()); ++i) {
      const long a = std::max(0L, i - half), b = std::min(static_cast<long>(buf.size()), i + half + 1);
      env[static_cast<std::size_t>(i)] = (cum[static_cast<std::size_t>(b)] - cum[static_cast<std::size_t>(a)]) / static_cast<double>(b - a);
    }
    // Against the median of the background (not the low percentile used for triggering), so
    // ordinary background fluctuations do not extend the walk back.
    std::vector<double> hist(floor_levels_.begin(), floor_levels_.end());
    double typical = floor;
    if (!hist.empty()) {
      std::nth_element(hist.begin(), hist.begin() + static_cast<long>(hist.size() / 2), hist.end());
      typical = std::max(floor, hist[hist.size() / 2]);
    }
    const double thr = std::pow(10.0, (typical + 6.0) / 10.0);
    const std::size_t frame_off = buf.size() - frame_len_;
    std::size_t peak = frame_off;
    for (std::size_t i = frame_off; i < buf.size(); ++i)
      if (env[i] > env[peak]) peak = i;
    std::size_t start = peak;
    while (start > 0 && env[start - 1] >= thr) --start;
    const std::size_t buf_origin = seen_ - buf.size();
    found_.push_back({buf_origin + start, level, floor});
    have_triggered_ = true;
    refractory_until_ = buf_origin + start + static_cast<std::size_t>(config_.refractory_s * config_.sample_rate);
  }

  recent_levels_.push_back(level);
  while (recent_levels_.size() > rise_frames) recent_levels_.pop_front();
  // The floor is frozen during events so a long loud sound does not become "background".
  if (!(have_triggered_ && frame_start < refractory_until_)) {
    floor_levels_.push_back(level);
    const auto max_frames = static_cast<std::size_t>(config_.floor_window_s / config_.frame_s);
    while (floor_levels_.size() > max_frames) floor_levels_.pop_front();
  }
}

}  // namespace startle::audio
