// im2col / col2im for 3x3-style "same" convolutions on one [C, H, W] plane stack. Shared by the
// forward-only inference network and the trainer (the trainer depends on this, never the reverse).
#pragma once
#include <cstddef>

namespace startle::sound::nn {

// col has (c * k * k) rows and (h * w) columns, row-major; zero padding of k / 2 on each side.
template <typename S>
void im2col(const S* x, int c, int h, int w, int k, S* col) {
  const int pad = k / 2;
  const std::ptrdiff_t hw = static_cast<std::ptrdiff_t>(h) * w;
  for (int ci = 0; ci < c; ++ci)
    for (int ky = 0; ky < k; ++ky)
      for (int kx = 0; kx < k; ++kx) {
        S* row = col + (static_cast<std::ptrdiff_t>(ci) * k * k + ky * k + kx) * hw;
        const S* plane = x + static_cast<std::ptrdiff_t>(ci) * hw;
        for (int y = 0; y < h; ++y) {
          const int sy = y + ky - pad;
          S* out = row + static_cast<std::ptrdiff_t>(y) * w;
          if (sy < 0 || sy >= h) {
            for (int xx = 0; xx < w; ++xx) out[xx] = S(0);
            continue;
          }
          const S* in = plane + static_cast<std::ptrdiff_t>(sy) * w;
          const int shift = kx - pad;
          for (int xx = 0; xx < w; ++xx) {
            const int sx = xx + shift;
            out[xx] = (sx >= 0 && sx < w) ? in[sx] : S(0);
          }
        }
      }
}

// The adjoint of im2col: accumulates col back into dx (which the caller zeroes first).
template <typename S>
void col2im_add(const S* col, int c, int h, int w, int k, S* dx) {
  const int pad = k / 2;
  const std::ptrdiff_t hw = static_cast<std::ptrdiff_t>(h) * w;
  for (int ci = 0; ci < c; ++ci)
    for (int ky = 0; ky < k; ++ky)
      for (int kx = 0; kx < k; ++kx) {
        const S* row = col + (static_cast<std::ptrdiff_t>(ci) * k * k + ky * k + kx) * hw;
        S* plane = dx + static_cast<std::ptrdiff_t>(ci) * hw;
        for (int y = 0; y < h; ++y) {
          const int sy = y + ky - pad;
          if (sy < 0 || sy >= h) continue;
          const S* in = row + static_cast<std::ptrdiff_t>(y) * w;
          S* out = plane + static_cast<std::ptrdiff_t>(sy) * w;
          const int shift = kx - pad;
          for (int xx = 0; xx < w; ++xx) {
            const int sx = xx + shift;
            if (sx >= 0 && sx < w) out[sx] += in[xx];
          }
        }
      }
}

}  // namespace startle::sound::nn
