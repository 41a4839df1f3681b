#include "core/audio/real_fft.hpp"

#include <fftw3.h>

#include <cstring>
#include <mutex>
#include <utility>

#include "core/audio/audio_error.hpp"

namespace startle::audio {
namespace {
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}
constexpr std::size_t kMaxFftSize = std::size_t{1} << 22;
}  // namespace

RealFft::RealFft(std::size_t n) : n_(n) {
  if (n < 2 || n > kMaxFftSize) throw AudioError("FFT size " + std::to_string(n) + " out of range 2.." + std::to_string(kMaxFftSize));
  std::lock_guard lock(planner_mutex());
  real_ = fftwf_alloc_real(n);
  auto* cplx = fftwf_alloc_complex(n / 2 + 1);
  complex_ = cplx;
  if (!real_ || !cplx) {
    release_locked();
    throw AudioError("FFT: out of memory");
  }
  const int size = static_cast<int>(n);
  forward_plan_ = fftwf_plan_dft_r2c_1d(size, real_, cplx, FFTW_ESTIMATE);
  inverse_plan_ = fftwf_plan_dft_c2r_1d(size, cplx, real_, FFTW_ESTIMATE);
  if (!forward_plan_ || !inverse_plan_) {
    release_locked();
    throw AudioError("FFT: planning failed");
  }
}

RealFft::~RealFft() { release(); }

RealFft::RealFft(RealFft&& other) noexcept
    : n_(std::exchange(other.n_, 0)),
      real_(std::exchange(other.real_, nullptr)),
      complex_(std::exchange(other.complex_, nullptr)),
      forward_plan_(std::exchange(other.forward_plan_, nullptr)),
      inverse_plan_(std::exchange(other.inverse_plan_, nullptr)) {}

RealFft& RealFft::operator=(RealFft&& other) noexcept {
  if (this != &other) {
    release();
    n_ = std::exchange(other.n_, 0);
    real_ = std::exchange(other.real_, nullptr);
    complex_ = std::exchange(other.complex_, nullptr);
    forward_plan_ = std::exchange(other.forward_plan_, nullptr);
    inverse_plan_ = std::exchange(other.inverse_plan_, nullptr);
  }
  return *this;
}

void RealFft::release() {
  if (!real_ && !complex_ && !forward_plan_ && !inverse_plan_) return;
  std::lock_guard lock(planner_mutex());
  release_locked();
}

void RealFft::release_locked() {
  if (forward_plan_) fftwf_destroy_plan(static_cast<fftwf_plan>(forward_plan_));
  if (inverse_plan_) fftwf_destroy_plan(static_cast<fftwf_plan>(inverse_plan_));
  if (real_) fftwf_free(real_);
  if (complex_) fftwf_free(complex_);
  forward_plan_ = inverse_plan_ = nullptr;
  real_ = nullptr;
  complex_ = nullptr;
}

void RealFft::forward(const float* input, std::complex<float>* output) {
  std::memcpy(real_, input, n_ * sizeof(float));
  fftwf_execute(static_cast<fftwf_plan>(forward_plan_));
  std::memcpy(static_cast<void*>(output), complex_, bins() * sizeof(fftwf_complex));
}

void RealFft::inverse(const std::complex<float>* input, float* output) {
  std::memcpy(complex_, static_cast<const void*>(input), bins() * sizeof(fftwf_complex));
  fftwf_execute(static_cast<fftwf_plan>(inverse_plan_));
  const float scale = 1.0f / static_cast<float>(n_);
  for (std::size_t i = 0; i < n_; ++i) output[i] = real_[i] * scale;
}

}  // namespace startle::audio
