// A reusable real-to-complex / complex-to-real FFT of one size (FFTW3 single precision).
// FFTW's planner is not thread-safe, so plan creation is serialised; execution is not.
#pragma once
#include <complex>
#include <cstddef>
#include <vector>

namespace startle::audio {

class RealFft {
 public:
  explicit RealFft(std::size_t n);
  ~RealFft();
  RealFft(const RealFft&) = delete;
  RealFft& operator=(const RealFft&) = delete;
  RealFft(RealFft&& other) noexcept;
  RealFft& operator=(RealFft&& other) noexcept;

  std::size_t size() const { return n_; }
  std::size_t bins() const { return n_ / 2 + 1; }
  // input.size() must be size(); output gets bins() values (unnormalised, e^{-i2πkn/N}).
  void forward(const float* input, std::complex<float>* output);
  // bins() values in, size() values out, scaled by 1/N so inverse(forward(x)) == x.
  void inverse(const std::complex<float>* input, float* output);

 private:
  void release();
  void release_locked();  // caller holds the planner lock
  std::size_t n_ = 0;
  float* real_ = nullptr;
  void* complex_ = nullptr;  // fftwf_complex*
  void* forward_plan_ = nullptr;
  void* inverse_plan_ = nullptr;
};

}  // namespace startle::audio
