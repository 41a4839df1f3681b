#include "core/audio/mic_array_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <string>

#include "core/audio/real_fft.hpp"

namespace startle::audio {
namespace {

constexpr int kSincHalfWidth = 16;  // taps each side for exact (early) paths
constexpr std::size_t kMaxRenderFrames = std::size_t{1} << 22;

// Adds a band-limited impulse of `gain` at fractional position `pos` (Hann-windowed sinc).
void add_sinc_tap(std::vector<float>& ir, double pos, double gain) {
  const auto base = static_cast<long>(std::floor(pos));
  for (long k = base - kSincHalfWidth + 1; k <= base + kSincHalfWidth; ++k) {
    if (k < 0 || k >= static_cast<long>(ir.size())) continue;
    const double x = static_cast<double>(k) - pos;
    const double sinc = std::abs(x) < 1e-9 ? 1.0 : std::sin(std::numbers::pi * x) / (std::numbers::pi * x);
    const double win = 0.5 * (1.0 + std::cos(std::numbers::pi * x / kSincHalfWidth));
    ir[static_cast<std::size_t>(k)] += static_cast<float>(gain * sinc * win);
  }
}

// Late reflections only need the right energy at the right time: linear interpolation.
void add_linear_tap(std::vector<float>& ir, double pos, double gain) {
  const auto base = static_cast<long>(std::floor(pos));
  const double frac = pos - static_cast<double>(base);
  if (base >= 0 && base < static_cast<long>(ir.size())) ir[static_cast<std::size_t>(base)] += static_cast<float>(gain * (1 - frac));
  if (base + 1 >= 0 && base + 1 < static_cast<long>(ir.size())) ir[static_cast<std::size_t>(base + 1)] += static_cast<float>(gain * frac);
}

std::vector<float> fft_convolve(const std::vector<float>& signal, const std::vector<float>& ir, std::size_t offset) {
  std::size_t n = 1;
  while (n < signal.size() + ir.size()) n <<= 1;
  RealFft fft(n);
  std::vector<float> a(n, 0.0f), b(n, 0.0f);
  std::copy(signal.begin(), signal.end(), a.begin());
  std::copy(ir.begin(), ir.end(), b.begin());
  std::vector<std::complex<float>> A(fft.bins()), B(fft.bins());
  fft.forward(a.data(), A.data());
  fft.forward(b.data(), B.data());
  for (std::size_t k = 0; k < A.size(); ++k) A[k] *= B[k];
  fft.inverse(A.data(), a.data());
  std::vector<float> out(signal.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = a[i + offset];
  return out;
}

double active_power(const std::vector<std::vector<float>>& chans, int sample_rate) {
  // Mean power over 50 ms frames within 20 dB of the loudest frame, so silence in the clip
  // does not inflate the SNR.
  const std::size_t frame = std::max<std::size_t>(1, static_cast<std::size_t>(sample_rate / 20));
  std::vector<double> powers;
  const std::size_t n = chans.front().size();
  for (std::size_t s = 0; s < n; s += frame) {
    double p = 0;
    std::size_t count = 0;
    for (const auto& ch : chans)
      for (std::size_t i = s; i < std::min(n, s + frame); ++i, ++count) p += double(ch[i]) * ch[i];
    powers.push_back(count ? p / static_cast<double>(count) : 0.0);
  }
  const double peak = *std::max_element(powers.begin(), powers.end());
  double sum = 0;
  int active = 0;
  for (double p : powers)
    if (p >= peak * 0.01) sum += p, ++active;
  return active ? sum / active : 0.0;
}

std::vector<float> looped_segment(const std::vector<float>& noise, std::size_t frames, std::size_t start, int sample_rate) {
  // Loop with a short raised-cosine crossfade so the splice is not a click (a click would be
  // a false onset).
  const std::size_t len = noise.size();
  const std::size_t fade = std::min<std::size_t>(len / 4, static_cast<std::size_t>(sample_rate / 50));
  const std::size_t period = len - fade;
  std::vector<float> out(frames);
  for (std::size_t i = 0; i < frames; ++i) {
    const std::size_t p = (start + i) % period;
    float v = noise[p];
    if (p < fade) {
      const double w = 0.5 - 0.5 * std::cos(std::numbers::pi * (static_cast<double>(p) + 0.5) / static_cast<double>(fade));
      v = static_cast<float>(w * noise[p] + (1 - w) * noise[period + p]);
    }
    out[i] = v;
  }
  return out;
}

}  // namespace

std::array<double, 4> arrival_delays_s(const MicArray& mics, const Eigen::Vector3d& source, double c) {
  std::array<double, 4> d{};
  for (std::size_t i = 0; i < 4; ++i) d[i] = (source - mics.positions[i]).norm() / c;
  return d;
}

double rms_dbfs(const std::vector<float>& s) {
  double p = 0;
  for (float v : s) p += double(v) * v;
  if (s.empty() || p <= 0) return -200.0;
  return 10.0 * std::log10(p / static_cast<double>(s.size()));
}

std::vector<float> generate_fan_noise(std::size_t frames, int sample_rate, std::uint64_t seed) {
  if (sample_rate <= 0) throw AudioError("fan noise: bad sample rate");
  if (frames > kMaxRenderFrames) throw AudioError("fan noise: too long");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> phase(0.0, 2 * std::numbers::pi);
  // Pink-ish: sum of three one-pole low-passed white noises at spread corners.
  const double corners[3] = {200.0, 1200.0, 5000.0};
  double state[3] = {0, 0, 0};
  double alpha[3];
  for (int k = 0; k < 3; ++k) alpha[k] = std::exp(-2 * std::numbers::pi * corners[k] / sample_rate);
  const double hum_hz = 95.0 + 20.0 * std::uniform_real_distribution<double>(0, 1)(rng);
  const double ph[3] = {phase(rng), phase(rng), phase(rng)};
  std::vector<float> out(frames);
  double power = 0;
  for (std::size_t i = 0; i < frames; ++i) {
    double v = 0;
    for (int k = 0; k < 3; ++k) {
      state[k] = alpha[k] * state[k] + (1 - alpha[k]) * gauss(rng);
      v += state[k] * (k == 0 ? 3.0 : k == 1 ? 1.5 : 0.8);
    }
    const double t = static_cast<double>(i) / sample_rate;
    for (int h = 1; h <= 3; ++h) v += 0.15 / h * std::sin(2 * std::numbers::pi * hum_hz * h * t + ph[h - 1]);
    out[i] = static_cast<float>(v);
    power += v * v;
  }
  const double scale = frames ? 1.0 / std::sqrt(power / static_cast<double>(frames) + 1e-30) : 1.0;
  for (auto& v : out) v = static_cast<float>(v * scale);
  return out;
}

AudioClip render_from_direction(const std::vector<float>& mono, int sample_rate, const MicArray& mics, const RenderOptions& o) {
  if (mono.empty()) throw AudioError("render: empty input signal");
  if (mono.size() > kMaxRenderFrames) throw AudioError("render: input too long");
  if (sample_rate <= 0 || sample_rate > 384000) throw AudioError("render: bad sample rate " + std::to_string(sample_rate));
  for (float v : mono)
    if (!std::isfinite(v)) throw AudioError("render: input contains NaN or infinity");
  if (!(o.distance_m > 0.05) || !std::isfinite(o.distance_m)) throw AudioError("render: distance must be > 0.05 m");
  if (!(o.rt60_s >= 0) || o.rt60_s > 5.0) throw AudioError("render: rt60_s must be in [0, 5]");
  if (!std::isfinite(o.azimuth_deg) || !(std::abs(o.elevation_deg) <= 90)) throw AudioError("render: bad direction");
  if (!(o.speed_of_sound > 100 && o.speed_of_sound < 2000)) throw AudioError("render: bad speed of sound");
  if (o.noise && o.noise->size() < 16) throw AudioError("render: noise clip too short");

  const double c = o.speed_of_sound;
  const double fs = sample_rate;
  const Eigen::Vector3d src = o.distance_m * direction_vector(o.azimuth_deg, o.elevation_deg);
  const double gain = std::pow(10.0, o.gain_db / 20.0);
  const double ref_delay = o.keep_propagation_delay ? 0.0 : o.distance_m / c * fs;  // samples
  const std::size_t offset = kSincHalfWidth + 8;

  struct Path {
    Eigen::Vector3d pos;  // image source, head frame
    double amplitude;     // reflection loss only
  };
  std::vector<Path> paths;
  double ir_seconds = 0;
  if (o.rt60_s <= 0) {
    paths.push_back({src, 1.0});
  } else {
    const Eigen::Vector3d L = o.room.size;
    const Eigen::Vector3d a = o.room.array_position;
    if ((L.array() <= 0.5).any()) throw AudioError("render: room dimensions must exceed 0.5 m");
    const Eigen::Vector3d s_room = a + src;
    for (int d = 0; d < 3; ++d) {
      if (a[d] <= 0.1 || a[d] >= L[d] - 0.1) throw AudioError("render: microphone array outside the room");
      if (s_room[d] <= 0.05 || s_room[d] >= L[d] - 0.05) throw AudioError("render: source outside the room (reduce distance_m)");
    }
    // Sabine: RT60 = 0.161 V / (S α), the same absorption α on every wall.
    const double volume = L.prod();
    const double surface = 2 * (L.x() * L.y() + L.x() * L.z() + L.y() * L.z());
    const double alpha = std::min(1.0, 0.161 * volume / (surface * o.rt60_s));
    const double beta = std::sqrt(1.0 - alpha);
    ir_seconds = o.rt60_s;
    const double max_path = c * ir_seconds + o.distance_m;
    int n_max[3];
    for (int d = 0; d < 3; ++d) n_max[d] = static_cast<int>(std::ceil(max_path / (2 * L[d]))) + 1;
    for (int nx = -n_max[0]; nx <= n_max[0]; ++nx)
      for (int ny = -n_max[1]; ny <= n_max[1]; ++ny)
        for (int nz = -n_max[2]; nz <= n_max[2]; ++nz)
          for (int px = 0; px <= 1; ++px)
            for (int py = 0; py <= 1; ++py)
              for (int pz = 0; pz <= 1; ++pz) {
                const int n[3] = {nx, ny, nz}, p[3] = {px, py, pz};
                Eigen::Vector3d img;
                int reflections = 0;
                for (int d = 0; d < 3; ++d) {
                  img[d] = (1 - 2 * p[d]) * s_room[d] + 2 * n[d] * L[d];
                  reflections += std::abs(n[d] - p[d]) + std::abs(n[d]);
                }
                const Eigen::Vector3d rel = img - a;
                if (rel.norm() > max_path) continue;
                paths.push_back({rel, std::pow(beta, reflections)});
              }
  }

  const std::size_t ir_len = offset + kSincHalfWidth + 8 +
                             static_cast<std::size_t>(std::ceil((ir_seconds + (o.keep_propagation_delay ? o.distance_m / c : 0.0) + mics.aperture() / c) * fs));
  AudioClip out;
  out.sample_rate = sample_rate;
  const double early_limit = 0.02 * fs;  // exact sinc taps for the first 20 ms after the direct sound
  for (std::size_t m = 0; m < 4; ++m) {
    std::vector<float> ir(ir_len, 0.0f);
    const double direct_delay = (src - mics.positions[m]).norm() / c * fs - ref_delay;
    for (std::size_t k = 0; k < paths.size(); ++k) {
      const double r = (paths[k].pos - mics.positions[m]).norm();
      const double delay = r / c * fs - ref_delay;
      const double amp = gain * paths[k].amplitude * o.distance_m / std::max(r, 0.01);
      const double pos = static_cast<double>(offset) + delay;
      if (pos < 0 || pos >= static_cast<double>(ir_len)) continue;
      if (delay - direct_delay < early_limit) add_sinc_tap(ir, pos, amp);
      else add_linear_tap(ir, pos, amp);
    }
    out.channels.push_back(fft_convolve(mono, ir, offset));
  }

  const bool want_noise = std::isfinite(o.noise_dbfs) || std::isfinite(o.snr_db);
  if (want_noise) {
    double noise_power = 0;
    if (std::isfinite(o.noise_dbfs)) noise_power = std::pow(10.0, o.noise_dbfs / 10.0);
    else noise_power = active_power(out.channels, sample_rate) / std::pow(10.0, o.snr_db / 10.0);
    std::mt19937_64 rng(o.seed * 0x9E3779B97F4A7C15ull + 17);
    for (std::size_t m = 0; m < 4; ++m) {
      std::vector<float> n;
      if (o.noise) {
        const std::size_t start = std::uniform_int_distribution<std::size_t>(0, o.noise->size() - 1)(rng);
        n = looped_segment(*o.noise, mono.size(), start, sample_rate);
      } else {
        n = generate_fan_noise(mono.size(), sample_rate, rng());
      }
      const double p = std::pow(10.0, rms_dbfs(n) / 10.0);
      const double scale = p > 0 ? std::sqrt(noise_power / p) : 0.0;
      for (std::size_t i = 0; i < n.size(); ++i) out.channels[m][i] += static_cast<float>(scale * n[i]);
    }
  }
  for (auto& ch : out.channels)
    for (auto& v : ch) v = std::clamp(v, -1.0f, 1.0f);
  return out;
}

}  // namespace startle::audio
