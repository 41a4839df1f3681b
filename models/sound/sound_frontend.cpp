#include "models/sound/sound_frontend.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/audio/audio_io.hpp"

namespace startle::sound {

void FrontendConfig::validate() const {
  auto bad = [](const std::string& m) { throw std::invalid_argument("sound frontend: " + m); };
  if (mel.sample_rate < 1000 || mel.sample_rate > 192000) bad("sample_rate must be in 1000..192000");
  if (mel.n_mels < 4 || mel.n_mels > 512) bad("n_mels must be in 4..512");
  if (mel.hop < 1 || mel.win_length < 1 || mel.n_fft < mel.win_length) bad("need hop >= 1 and n_fft >= win_length >= 1");
  if (window_frames < 4 || window_frames > 100000) bad("window_frames must be in 4..100000");
  if (hop_frames < 1 || hop_frames > window_frames) bad("hop_frames must be in 1..window_frames");
  if (!(floor_db < 0)) bad("floor_db must be negative");
  if (db_reference != "window_max" && db_reference != "absolute") bad("db_reference must be window_max or absolute");
  if (!band_mean.empty() && band_mean.size() != static_cast<std::size_t>(mel.n_mels)) bad("band_mean needs n_mels values");
  if (!band_std.empty() && band_std.size() != static_cast<std::size_t>(mel.n_mels)) bad("band_std needs n_mels values");
  for (float s : band_std)
    if (!(s > 0)) bad("band_std values must be positive");
}

nlohmann::json frontend_to_json(const FrontendConfig& f) {
  return {{"sample_rate", f.mel.sample_rate}, {"n_fft", f.mel.n_fft}, {"win_length", f.mel.win_length},
          {"hop", f.mel.hop}, {"n_mels", f.mel.n_mels}, {"fmin", f.mel.fmin}, {"fmax", f.mel.fmax},
          {"top_db", f.mel.top_db}, {"window_frames", f.window_frames}, {"hop_frames", f.hop_frames},
          {"db_reference", f.db_reference}, {"floor_db", f.floor_db}, {"band_mean", f.band_mean}, {"band_std", f.band_std}};
}

FrontendConfig frontend_from_json(const nlohmann::json& j) {
  FrontendConfig f;
  try {
    f.mel.sample_rate = j.at("sample_rate").get<int>();
    f.mel.n_fft = j.at("n_fft").get<int>();
    f.mel.win_length = j.at("win_length").get<int>();
    f.mel.hop = j.at("hop").get<int>();
    f.mel.n_mels = j.at("n_mels").get<int>();
    f.mel.fmin = j.at("fmin").get<float>();
    f.mel.fmax = j.at("fmax").get<float>();
    f.mel.top_db = j.value("top_db", f.mel.top_db);
    f.window_frames = j.at("window_frames").get<int>();
    f.hop_frames = j.at("hop_frames").get<int>();
    f.db_reference = j.value("db_reference", f.db_reference);
    f.floor_db = j.value("floor_db", f.floor_db);
    f.band_mean = j.value("band_mean", std::vector<float>{});
    f.band_std = j.value("band_std", std::vector<float>{});
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("sound frontend: ") + e.what());
  }
  f.validate();
  return f;
}

Eigen::MatrixXf clip_log_mel(const audio::AudioClip& clip, const FrontendConfig& f) {
  if (clip.channel_count() == 0 || clip.frames() == 0) throw std::invalid_argument("sound classifier: empty clip");
  if (clip.sample_rate == f.mel.sample_rate) return audio::log_mel_spectrogram(clip.mono(), f.mel);
  audio::AudioClip mono;
  mono.sample_rate = clip.sample_rate;
  mono.channels.push_back(clip.mono());
  return audio::log_mel_spectrogram(audio::resample(mono, f.mel.sample_rate).mono(), f.mel);
}

std::vector<int> window_starts(int n_frames, const FrontendConfig& f) {
  if (n_frames <= f.window_frames) return {0};
  const int span = n_frames - f.window_frames;
  const int count = (span + f.hop_frames - 1) / f.hop_frames + 1;
  std::vector<int> starts(count);
  for (int i = 0; i < count; ++i) starts[i] = static_cast<int>(std::lround(static_cast<double>(span) * i / (count - 1)));
  return starts;
}

void normalise_window(std::vector<float>& db, const FrontendConfig& f) {
  float peak = -std::numeric_limits<float>::infinity(), low = std::numeric_limits<float>::infinity();
  for (float v : db)
    if (std::isfinite(v)) {
      peak = std::max(peak, v);
      low = std::min(low, v);
    }
  if (!std::isfinite(peak)) peak = low = 0;
  const bool absolute = f.db_reference == "absolute";
  const int m = f.mel.n_mels, w = f.window_frames;
  for (int b = 0; b < m; ++b) {
    const float mean = f.band_mean.empty() ? 0.0f : f.band_mean[b];
    const float inv = f.band_std.empty() ? 1.0f : 1.0f / f.band_std[b];
    for (int t = 0; t < w; ++t) {
      float& v = db[static_cast<std::size_t>(b) * w + t];
      const float rel = absolute ? (std::isfinite(v) ? v : low) : (std::isfinite(v) ? std::max(v - peak, f.floor_db) : f.floor_db);
      v = (rel - mean) * inv;
    }
  }
}

FeatureWindow make_window(const Eigen::MatrixXf& log_mel_db, int start, const FrontendConfig& f) {
  if (log_mel_db.rows() != f.mel.n_mels) throw std::invalid_argument("sound frontend: spectrogram has the wrong number of mel bands");
  const int m = f.mel.n_mels, w = f.window_frames;
  FeatureWindow out;
  out.values.assign(static_cast<std::size_t>(m) * w, -std::numeric_limits<float>::infinity());
  double power = 0;
  const int avail = std::max(0, std::min<int>(w, static_cast<int>(log_mel_db.cols()) - start));
  for (int b = 0; b < m; ++b)
    for (int t = 0; t < avail; ++t) {
      const float v = log_mel_db(b, start + t);
      out.values[static_cast<std::size_t>(b) * w + t] = v;
      if (std::isfinite(v)) power += std::pow(10.0, v / 10.0);
    }
  out.weight = power / (static_cast<double>(m) * std::max(1, avail));
  normalise_window(out.values, f);
  return out;
}

std::vector<FeatureWindow> make_windows(const Eigen::MatrixXf& log_mel_db, const FrontendConfig& f) {
  std::vector<FeatureWindow> out;
  for (int s : window_starts(static_cast<int>(log_mel_db.cols()), f)) out.push_back(make_window(log_mel_db, s, f));
  return out;
}

std::vector<float> pool_windows(const std::vector<std::vector<float>>& probs, const std::vector<double>& weights) {
  if (probs.empty()) throw std::invalid_argument("pool_windows: no windows");
  double total = 0;
  for (double w : weights) total += w;
  std::vector<double> acc(probs.front().size(), 0.0);
  for (std::size_t i = 0; i < probs.size(); ++i) {
    const double w = total > 0 ? weights[i] / total : 1.0 / probs.size();
    for (std::size_t c = 0; c < acc.size(); ++c) acc[c] += w * probs[i][c];
  }
  return std::vector<float>(acc.begin(), acc.end());
}

}  // namespace startle::sound
