#include "models/sound/train/augment.hpp"

#include <algorithm>
#include <cmath>

#include "core/audio/spectrogram.hpp"

namespace startle::sound::train {

Eigen::MatrixXf db_to_power(const Eigen::MatrixXf& db) {
  return db.unaryExpr([](float v) { return std::isfinite(v) ? std::pow(10.0f, v / 10.0f) : 0.0f; });
}

Eigen::MatrixXf random_crop(const Eigen::MatrixXf& power, int frames, std::mt19937& rng) {
  const int m = static_cast<int>(power.rows()), t = static_cast<int>(power.cols());
  Eigen::MatrixXf crop = Eigen::MatrixXf::Zero(m, frames);
  if (t <= frames) {
    const int offset = std::uniform_int_distribution<int>(0, frames - t)(rng);
    crop.middleCols(offset, t) = power;
    return crop;
  }
  const int span = t - frames;
  const int step = 5;
  std::vector<double> weights;
  Eigen::RowVectorXf col_power = power.colwise().sum();
  for (int s = 0; s <= span; s += step) weights.push_back(std::sqrt(static_cast<double>(col_power.segment(s, frames).sum()) + 1e-12));
  int start = std::discrete_distribution<int>(weights.begin(), weights.end())(rng) * step;
  start = std::clamp(start + std::uniform_int_distribution<int>(-step, step)(rng), 0, span);
  crop = power.middleCols(start, frames);
  return crop;
}

int stretched_crop_frames(int frames, const AugmentOptions& o, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (o.stretch_max <= 0 || u(rng) >= o.stretch_probability) return frames;
  const double log_max = std::log1p(o.stretch_max);
  const double factor = std::exp((2 * u(rng) - 1) * log_max);
  return std::max(4, static_cast<int>(std::lround(frames * factor)));
}

Eigen::MatrixXf resample_frames(const Eigen::MatrixXf& power, int frames) {
  const int m = static_cast<int>(power.rows()), t = static_cast<int>(power.cols());
  if (t == frames || t == 0) return power;
  Eigen::MatrixXf out(m, frames);
  const double scale = frames > 1 ? static_cast<double>(t - 1) / (frames - 1) : 0.0;
  for (int c = 0; c < frames; ++c) {
    const double x = c * scale;
    const int i = std::min(t - 1, static_cast<int>(x));
    const int j = std::min(t - 1, i + 1);
    const float a = static_cast<float>(x - i);
    out.col(c) = (1 - a) * power.col(i) + a * power.col(j);
  }
  return out;
}

Eigen::MatrixXf shift_bands(const Eigen::MatrixXf& power, double bands) {
  const int m = static_cast<int>(power.rows());
  Eigen::MatrixXf out(m, power.cols());
  for (int b = 0; b < m; ++b) {
    const double x = std::clamp(b - bands, 0.0, static_cast<double>(m - 1));
    const int i = static_cast<int>(x);
    const int j = std::min(m - 1, i + 1);
    const float a = static_cast<float>(x - i);
    out.row(b) = (1 - a) * power.row(i) + a * power.row(j);
  }
  return out;
}

void band_limit(Eigen::MatrixXf& crop, const audio::MelConfig& mel, const AugmentOptions& o, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (o.bandlimit_probability <= 0 || u(rng) >= o.bandlimit_probability) return;
  const double cutoff = o.bandlimit_min_hz + u(rng) * std::max(0.0, mel.fmax - o.bandlimit_min_hz);
  const double lo = audio::hz_to_mel(mel.fmin), hi = audio::hz_to_mel(mel.fmax);
  const int m = static_cast<int>(crop.rows());
  for (int b = 0; b < m; ++b) {
    const double centre = audio::mel_to_hz(lo + (b + 1) * (hi - lo) / (m + 1));
    if (centre > cutoff) crop.row(b) *= 1e-6f;
  }
}

void pitch_perturb(Eigen::MatrixXf& crop, const AugmentOptions& o, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (o.pitch_max_bands <= 0 || u(rng) >= o.pitch_probability) return;
  crop = shift_bands(crop, (2 * u(rng) - 1) * o.pitch_max_bands);
}

void augment_power(Eigen::MatrixXf& crop, const std::vector<Eigen::MatrixXf>& backgrounds, double hop_s, const AugmentOptions& o, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int m = static_cast<int>(crop.rows()), t = static_cast<int>(crop.cols());
  // Random smooth EQ: a tilt plus two cosines across the mel axis, in dB.
  if (o.eq_max_db > 0) {
    const double tilt = (2 * u(rng) - 1) * o.eq_max_db, a1 = (2 * u(rng) - 1) * o.eq_max_db / 2, a2 = (2 * u(rng) - 1) * o.eq_max_db / 2;
    for (int b = 0; b < m; ++b) {
      const double x = (b + 0.5) / m;
      const double g_db = tilt * (x - 0.5) + a1 * std::cos(M_PI * x) + a2 * std::cos(2 * M_PI * x);
      crop.row(b) *= static_cast<float>(std::pow(10.0, g_db / 10.0));
    }
  }
  // Late reverberation: an exponentially decaying power tail (decay set by a random RT60).
  if (u(rng) < o.reverb_probability) {
    const double rt60 = 0.1 + u(rng) * std::max(0.0, o.rt60_max_s - 0.1);
    const float alpha = static_cast<float>(std::exp(-6.9078 * hop_s / rt60));
    const float wet = static_cast<float>(0.2 + 0.8 * u(rng));
    std::vector<float> tail(m, 0.0f);
    for (int c = 0; c < t; ++c)
      for (int b = 0; b < m; ++b) {
        tail[b] = alpha * tail[b] + (1 - alpha) * crop(b, c);
        crop(b, c) += wet * tail[b];
      }
  }
  if (u(rng) < o.mix_probability) {
    const double signal = crop.mean();
    if (signal > 0) {
      Eigen::MatrixXf noise(m, t);
      if (backgrounds.empty() || u(rng) < o.synthetic_noise_share) {
        // Coloured noise: a random spectral slope, with the chi-square fluctuation of a noise periodogram.
        const double slope = (2 * u(rng) - 1) * 1.5;
        std::gamma_distribution<float> fluct(4.0f, 0.25f);
        for (int b = 0; b < m; ++b) {
          const float level = static_cast<float>(std::pow((b + 1.0) / m, -slope));
          for (int c = 0; c < t; ++c) noise(b, c) = level * fluct(rng);
        }
      } else {
        const auto& bg = backgrounds[std::uniform_int_distribution<std::size_t>(0, backgrounds.size() - 1)(rng)];
        noise = random_crop(bg, t, rng);
      }
      const double n = noise.mean();
      if (n > 0) {
        const double snr_db = o.snr_min_db + u(rng) * (o.snr_max_db - o.snr_min_db);
        crop += static_cast<float>(signal / (n * std::pow(10.0, snr_db / 10.0))) * noise;
      }
    }
  }
}

std::vector<float> power_to_input(const Eigen::MatrixXf& crop, const FrontendConfig& f) {
  const int m = static_cast<int>(crop.rows()), w = static_cast<int>(crop.cols());
  std::vector<float> v(static_cast<std::size_t>(m) * w);
  for (int b = 0; b < m; ++b)
    for (int c = 0; c < w; ++c) {
      const float p = crop(b, c);
      v[static_cast<std::size_t>(b) * w + c] = p > 0 ? 10.0f * std::log10(p) : -std::numeric_limits<float>::infinity();
    }
  normalise_window(v, f);
  return v;
}

void spec_augment(std::vector<float>& input, int n_mels, int frames, const AugmentOptions& o, std::mt19937& rng) {
  for (int k = 0; k < o.time_masks && o.time_mask_max > 0; ++k) {
    const int len = std::uniform_int_distribution<int>(0, std::min(o.time_mask_max, frames - 1))(rng);
    const int start = std::uniform_int_distribution<int>(0, frames - len)(rng);
    for (int b = 0; b < n_mels; ++b)
      for (int c = start; c < start + len; ++c) input[static_cast<std::size_t>(b) * frames + c] = 0.0f;
  }
  for (int k = 0; k < o.freq_masks && o.freq_mask_max > 0; ++k) {
    const int len = std::uniform_int_distribution<int>(0, std::min(o.freq_mask_max, n_mels - 1))(rng);
    const int start = std::uniform_int_distribution<int>(0, n_mels - len)(rng);
    for (int b = start; b < start + len; ++b)
      for (int c = 0; c < frames; ++c) input[static_cast<std::size_t>(b) * frames + c] = 0.0f;
  }
}

}  // namespace startle::sound::train
