// Generalised cross-correlation with phase transform (GCC-PHAT): the time difference of
// arrival between two microphone signals, with sub-sample resolution by spectral upsampling.
#pragma once
#include <complex>
#include <vector>

namespace startle::audio {

struct GccResult {
  double delay_s = 0;              // positive when b lags a: b(t) ≈ a(t − delay)
  double peak = 0;                 // correlation at the peak, ≤ 1 (1: perfectly coherent)
  std::vector<float> correlation;  // lags −max..+max in steps of lag_step_s
  double lag_step_s = 0;
};

// `interp` is the upsampling factor of the correlation (power of two, 1..64); max_delay_s
// bounds the search (e.g. the array aperture / c). Throws AudioError on empty/unequal input.
GccResult gcc_phat(const std::vector<float>& a, const std::vector<float>& b, int sample_rate, double max_delay_s, int interp = 16);

// Inverse real FFT of a half spectrum (n/2+1 bins of an n-point transform) zero-padded to
// n·interp points, returned circularly shifted so index max_lag·interp is lag 0 and only lags
// within ±max_lag samples are kept. Shared by gcc_phat and the DOA search.
std::vector<float> upsampled_correlation(const std::vector<std::complex<float>>& half_spectrum, std::size_t n, int interp, int max_lag);

}  // namespace startle::audio
