// How the photometric residual's spread grows with brightness, and the weights that follow.
// A camera's shot noise grows with the signal, and so does the Monte Carlo noise a render of the
// twin keeps (about 1.2 % of the radiance on the marker's cubes, 4 % in its dark parts), so one
// noise level for every pixel lets the brightest, noisiest pixels decide the pose. The pixels are
// sorted into bands of (nearly) equal count by the model's brightness; each band's spread is its
// robust sigma (1.4826 x the median absolute residual), and a pixel's residual and Jacobian are
// scaled by the overall sigma over its band's: weighted least squares, in the residual's units.
#pragma once

#include <cstddef>
#include <vector>

namespace semtwin::mapping {

struct NoiseBandsOptions {
  int bands = 6;             // 1: one noise level for all (every factor 1); at most 256
  double max_factor = 3.0;   // a quiet band weighs at most this much more (and a noisy one less)
  int min_pixels_per_band = 40;  // fewer used pixels per band: fewer bands
};

// factor[i] for each pixel with used[i] (1 elsewhere), from its brightness level[i] and its
// residual[i]. All three arrays have n entries; factor is resized to n. Keeps its buffers from
// call to call (the photometric step calls it every iteration).
class NoiseBands {
 public:
  void factors(const std::vector<double>& level, const std::vector<double>& residual, const std::vector<char>& used,
               const NoiseBandsOptions& options, std::vector<double>& factor);

 private:
  std::vector<double> levels_, all_, edges_;
  std::vector<std::vector<double>> magnitudes_;
  std::vector<int> band_;
};

// The same, with buffers of its own.
void noise_band_factors(const std::vector<double>& level, const std::vector<double>& residual,
                        const std::vector<char>& used, const NoiseBandsOptions& options, std::vector<double>& factor);

}  // namespace semtwin::mapping
