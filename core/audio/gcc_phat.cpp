#include "core/audio/gcc_phat.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/audio/audio_error.hpp"
#include "core/audio/real_fft.hpp"

namespace startle::audio {

std::vector<float> upsampled_correlation(const std::vector<std::complex<float>>& half, std::size_t n, int interp, int max_lag) {
  const std::size_t big = n * static_cast<std::size_t>(interp);
  RealFft fft(big);
  std::vector<std::complex<float>> padded(fft.bins(), {0.0f, 0.0f});
  for (std::size_t k = 0; k < half.size() && k < padded.size(); ++k) padded[k] = half[k];
  // The original Nyquist bin is shared between ± frequencies once zero-padded.
  if (interp > 1 && half.size() == n / 2 + 1) padded[n / 2] *= 0.5f;
  std::vector<float> r(big);
  fft.inverse(padded.data(), r.data());
  // inverse() divides by n·interp; rescale so a unit-magnitude spectrum peaks at ≈ 1.
  const auto scale = static_cast<float>(interp);
  const long m = static_cast<long>(max_lag) * interp;
  std::vector<float> out(static_cast<std::size_t>(2 * m + 1));
  for (long l = -m; l <= m; ++l) {
    const long idx = (l + static_cast<long>(big)) % static_cast<long>(big);
    out[static_cast<std::size_t>(l + m)] = r[static_cast<std::size_t>(idx)] * scale;
  }
  return out;
}

GccResult gcc_phat(const std::vector<float>& a, const std::vector<float>& b, int sample_rate, double max_delay_s, int interp) {
  if (a.empty() || a.size() != b.size()) throw AudioError("gcc_phat: signals must be non-empty and of equal length");
  if (a.size() > (std::size_t{1} << 20)) throw AudioError("gcc_phat: signals too long");
  if (sample_rate <= 0) throw AudioError("gcc_phat: bad sample rate");
  if (interp < 1 || interp > 64 || (interp & (interp - 1)) != 0) throw AudioError("gcc_phat: interp must be a power of two in 1..64");
  if (!(max_delay_s >= 0) || !std::isfinite(max_delay_s)) throw AudioError("gcc_phat: bad max_delay_s");
  std::size_t n = 2;
  while (n < 2 * a.size()) n <<= 1;  // linear (not circular) correlation
  const int max_lag = std::min(static_cast<int>(std::ceil(max_delay_s * sample_rate)), static_cast<int>(a.size()) - 1);
  RealFft fft(n);
  std::vector<float> pa(n, 0.0f), pb(n, 0.0f);
  std::copy(a.begin(), a.end(), pa.begin());
  std::copy(b.begin(), b.end(), pb.begin());
  std::vector<std::complex<float>> A(fft.bins()), B(fft.bins()), G(fft.bins());
  fft.forward(pa.data(), A.data());
  fft.forward(pb.data(), B.data());
  for (std::size_t k = 0; k < G.size(); ++k) {
    const std::complex<float> x = std::conj(A[k]) * B[k];
    const float mag = std::abs(x);
    G[k] = mag > 1e-20f ? x / mag : std::complex<float>(0.0f, 0.0f);
  }
  GccResult r;
  r.correlation = upsampled_correlation(G, n, interp, std::max(max_lag, 0));
  r.lag_step_s = 1.0 / (static_cast<double>(sample_rate) * interp);
  const auto it = std::max_element(r.correlation.begin(), r.correlation.end());
  const long centre = static_cast<long>(r.correlation.size() / 2);
  double idx = static_cast<double>(it - r.correlation.begin());
  // Parabolic refinement of the peak between upsampled lags.
  const auto i = static_cast<std::size_t>(it - r.correlation.begin());
  if (i > 0 && i + 1 < r.correlation.size()) {
    const double y0 = r.correlation[i - 1], y1 = r.correlation[i], y2 = r.correlation[i + 1];
    const double den = y0 - 2 * y1 + y2;
    if (std::abs(den) > 1e-12) idx += std::clamp(0.5 * (y0 - y2) / den, -0.5, 0.5);
  }
  r.delay_s = (idx - static_cast<double>(centre)) * r.lag_step_s;
  r.peak = *it;
  return r;
}

}  // namespace startle::audio
