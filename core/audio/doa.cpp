#include "core/audio/doa.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <string>

#include "core/audio/gcc_phat.hpp"
#include "core/audio/real_fft.hpp"

namespace startle::audio {
namespace {

double lookup(const std::vector<float>& r, double pos) {
  if (pos <= 0) return r.front();
  const double last = static_cast<double>(r.size() - 1);
  if (pos >= last) return r.back();
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return (1 - f) * r[i] + f * r[i + 1];
}

}  // namespace

Doa::Doa(const MicArray& mics, int sample_rate, const DoaConfig& config) : mics_(mics), sample_rate_(sample_rate), config_(config) {
  if (sample_rate <= 0 || sample_rate > 384000) throw AudioError("doa: bad sample rate");
  if (config.frame < 16 || config.frame > 16384 || (config.frame & (config.frame - 1)) != 0)
    throw AudioError("doa: frame must be a power of two in 16..16384");
  if (config.hop < 1 || config.hop > config.frame) throw AudioError("doa: hop must be in 1..frame");
  if (!(config.window_s > 0) || config.window_s > 5) throw AudioError("doa: window_s must be in (0, 5]");
  if (!(config.pre_onset_s >= 0) || !(config.noise_window_s >= 0) || !(config.onset_decay_s > 0))
    throw AudioError("doa: bad pre_onset_s/noise_window_s/onset_decay_s");
  if (!(config.fmin_hz >= 0) || !(config.fmax_hz > config.fmin_hz)) throw AudioError("doa: need 0 ≤ fmin < fmax");
  if (!(config.azimuth_step_deg > 0) || config.azimuth_step_deg > 45) throw AudioError("doa: azimuth_step_deg must be in (0, 45]");
  if (config.elevations_deg.empty()) throw AudioError("doa: no elevations to search");
  if (config.interp < 1 || config.interp > 64 || (config.interp & (config.interp - 1)) != 0)
    throw AudioError("doa: interp must be a power of two in 1..64");
  if (mics.aperture() <= 0.005 || mics.aperture() > 1.0) throw AudioError("doa: implausible microphone geometry");
  max_lag_ = static_cast<int>(std::ceil(mics.aperture() / config.speed_of_sound * sample_rate)) + 1;
  for (double el : config.elevations_deg) {
    if (std::abs(el) > 90) throw AudioError("doa: elevation outside ±90°");
    for (double az = -180 + config.azimuth_step_deg; az <= 180 + 1e-9; az += config.azimuth_step_deg) {
      Candidate c{az, el, {}};
      const Eigen::Vector3d u = direction_vector(az, el);
      for (std::size_t p = 0; p < kPairs.size(); ++p) {
        const auto& pr = kPairs[p];
        const double tau = (mics.positions[static_cast<std::size_t>(pr[0])] - mics.positions[static_cast<std::size_t>(pr[1])]).dot(u) / config.speed_of_sound;
        c.lag[p] = tau * sample_rate * config.interp;
      }
      grid_.push_back(c);
    }
  }
}

DoaResult Doa::estimate(const AudioClip& clip, std::size_t onset_frame) const {
  const auto pre = static_cast<std::size_t>(config_.pre_onset_s * sample_rate_);
  const auto win = static_cast<std::size_t>(config_.window_s * sample_rate_);
  const std::size_t begin = onset_frame > pre ? onset_frame - pre : 0;
  const std::size_t end = std::min(clip.frames(), onset_frame + win);
  return estimate_span(clip, begin, end, onset_frame);
}

DoaResult Doa::estimate_span(const AudioClip& clip, std::size_t begin, std::size_t end, std::size_t onset_frame) const {
  if (clip.channel_count() < 4) throw AudioError("doa: need 4 channels (front, rear, left, right), got " + std::to_string(clip.channel_count()));
  check_clip(clip, "doa");
  if (clip.sample_rate != sample_rate_)
    throw AudioError("doa: clip rate " + std::to_string(clip.sample_rate) + " != configured " + std::to_string(sample_rate_));
  end = std::min(end, clip.frames());
  const auto frame = static_cast<std::size_t>(config_.frame);
  const auto hop = static_cast<std::size_t>(config_.hop);
  if (begin >= end || end - begin < frame / 4) throw AudioError("doa: analysis span shorter than a quarter frame");

  const std::size_t n = 2 * frame;
  RealFft fft(n);
  const std::size_t bins = fft.bins();
  const std::vector<float> window = [&] {
    std::vector<float> w(frame);
    for (std::size_t i = 0; i < frame; ++i) w[i] = static_cast<float>(0.5 - 0.5 * std::cos(2 * std::numbers::pi * (i + 0.5) / frame));
    return w;
  }();
  const auto k_lo = static_cast<std::size_t>(std::max(1.0, std::ceil(config_.fmin_hz * n / sample_rate_)));
  const auto k_hi = std::min(bins - 1, static_cast<std::size_t>(std::floor(config_.fmax_hz * n / sample_rate_)));

  std::vector<float> buf(n);
  std::array<std::vector<std::complex<float>>, 4> X;
  for (auto& x : X) x.resize(bins);
  auto analyse = [&](std::size_t start) {
    for (std::size_t m = 0; m < 4; ++m) {
      std::fill(buf.begin(), buf.end(), 0.0f);
      const auto& ch = clip.channels[m];
      for (std::size_t i = 0; i < frame && start + i < end; ++i) buf[i] = ch[start + i] * window[i];
      fft.forward(buf.data(), X[m].data());
    }
  };

  // Noise spectrum from before the span (pre-roll), for per-bin SNR weights.
  std::array<std::vector<double>, 4> noise;
  for (auto& v : noise) v.assign(bins, 0.0);
  const auto noise_len = static_cast<std::size_t>(config_.noise_window_s * sample_rate_);
  if (noise_len >= frame && begin >= frame) {
    const std::size_t nb = begin > noise_len ? begin - noise_len : 0;
    int count = 0;
    for (std::size_t s = nb; s + frame <= begin; s += frame / 2, ++count) {
      // analyse() stops at `end`; the noise frames lie before `begin`, so read them directly.
      for (std::size_t m = 0; m < 4; ++m) {
        for (std::size_t i = 0; i < frame; ++i) buf[i] = clip.channels[m][s + i] * window[i];
        std::fill(buf.begin() + static_cast<long>(frame), buf.end(), 0.0f);
        fft.forward(buf.data(), X[m].data());
        for (std::size_t k = 0; k < bins; ++k) noise[m][k] += std::norm(X[m][k]);
      }
    }
    if (count > 0)
      for (auto& v : noise)
        for (auto& x : v) x /= count;
  }

  std::array<std::vector<std::complex<float>>, 6> G;
  std::array<double, 6> total_weight{};
  for (auto& g : G) g.assign(bins, {0.0f, 0.0f});
  std::size_t n_frames = end - begin <= frame ? 1 : 1 + (end - begin - frame + hop - 1) / hop;
  for (std::size_t t = 0; t < n_frames; ++t) {
    const std::size_t start = begin + t * hop;
    analyse(start);
    const double centre_s = (static_cast<double>(start) + frame / 2.0 - static_cast<double>(onset_frame)) / sample_rate_;
    const double wt = std::exp(-std::max(0.0, centre_s) / config_.onset_decay_s);
    for (std::size_t p = 0; p < kPairs.size(); ++p) {
      const auto i = static_cast<std::size_t>(kPairs[p][0]), j = static_cast<std::size_t>(kPairs[p][1]);
      for (std::size_t k = k_lo; k <= k_hi; ++k) {
        const std::complex<float> x = std::conj(X[i][k]) * X[j][k];
        const double mag = std::abs(x);
        if (mag < 1e-20) continue;
        const double nn = std::sqrt(noise[i][k] * noise[j][k]);
        const double w = wt * std::max(0.0, 1.0 - nn / mag);
        if (w <= 0) continue;
        G[p][k] += static_cast<float>(w / mag) * x;
        total_weight[p] += w;
      }
    }
  }

  std::array<std::vector<float>, 6> R;
  for (std::size_t p = 0; p < kPairs.size(); ++p) {
    // Scale so a perfectly coherent pair peaks at 1 (both ± frequencies contribute).
    const double norm = total_weight[p] > 0 ? static_cast<double>(n) / (2.0 * total_weight[p]) : 0.0;
    for (auto& g : G[p]) g *= static_cast<float>(norm);
    R[p] = upsampled_correlation(G[p], n, config_.interp, max_lag_);
  }
  const double centre = static_cast<double>(max_lag_) * config_.interp;
  auto srp = [&](const std::array<double, 6>& lag) {
    double s = 0;
    for (std::size_t p = 0; p < 6; ++p) s += lookup(R[p], centre + lag[p]);
    return s;
  };
  auto lags_for = [&](double az, double el) {
    std::array<double, 6> lag{};
    const Eigen::Vector3d u = direction_vector(az, el);
    for (std::size_t p = 0; p < kPairs.size(); ++p) {
      const auto& pr = kPairs[p];
      lag[p] = (mics_.positions[static_cast<std::size_t>(pr[0])] - mics_.positions[static_cast<std::size_t>(pr[1])]).dot(u) /
               config_.speed_of_sound * sample_rate_ * config_.interp;
    }
    return lag;
  };

  std::vector<double> scores(grid_.size());
  std::size_t best = 0;
  for (std::size_t c = 0; c < grid_.size(); ++c) {
    scores[c] = srp(grid_[c].lag);
    if (scores[c] > scores[best]) best = c;
  }
  DoaResult r;
  double best_score = scores[best];
  r.azimuth_deg = grid_[best].azimuth_deg;
  r.elevation_deg = grid_[best].elevation_deg;
  // Refine azimuth finely around the grid peak at the chosen elevation.
  const double step = config_.azimuth_step_deg;
  for (double d = -step; d <= step + 1e-9; d += step / 10) {
    const double az = grid_[best].azimuth_deg + d;
    const double s = srp(lags_for(az, grid_[best].elevation_deg));
    if (s > best_score) best_score = s, r.azimuth_deg = az;
  }
  r.azimuth_deg = wrap_azimuth_deg(r.azimuth_deg);
  // Best score near the front/back mirror (θ ↔ 180° − θ), any elevation.
  const double mirror = wrap_azimuth_deg(180.0 - r.azimuth_deg);
  double mirror_score = -1e9;
  if (azimuth_error_deg(mirror, r.azimuth_deg) > 20)
    for (std::size_t c = 0; c < grid_.size(); ++c)
      if (azimuth_error_deg(grid_[c].azimuth_deg, mirror) <= 10) mirror_score = std::max(mirror_score, scores[c]);
  r.front_back_margin = mirror_score > -1e8 ? std::max(0.0, (best_score - mirror_score) / 6.0) : 1.0;
  r.confidence = std::clamp(best_score / 6.0, 0.0, 1.0) * std::min(1.0, 0.5 + 5.0 * r.front_back_margin);
  r.pair_delays_s = lags_for(r.azimuth_deg, r.elevation_deg);
  for (auto& d : r.pair_delays_s) d /= static_cast<double>(sample_rate_) * config_.interp;
  return r;
}

}  // namespace startle::audio
