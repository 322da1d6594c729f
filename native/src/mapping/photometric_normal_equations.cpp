#include "mapping/photometric_normal_equations.hpp"

#include <cmath>

namespace semtwin::mapping {

// Compiled twice and picked at run time: four lanes on AVX2 machines, two elsewhere. No FMA (the
// avx2 target does not enable it), so both round alike.
__attribute__((target_clones("avx2", "default"))) void add_pixels(PhotometricNormalEquations& sums,
                                                                  const PixelLinearisation* pixels,
                                                                  const char* used, std::size_t n,
                                                                  const PixelGroups& groups, double huber_k) {
  constexpr int kDense = PhotometricNormalEquations::kDense;
  // On a local copy, which the compiler knows the pixels cannot alias: otherwise every sum is
  // reloaded after each store and nothing vectorises.
  PhotometricNormalEquations s = sums;
  for (std::size_t i = 0; i < n; ++i) {
    if (!used[i]) continue;
    const double* __restrict j = pixels[i].jacobian;
    const double r = pixels[i].residual, a = std::abs(r);
    const double weight = a <= huber_k ? 1.0 : huber_k / a;
    // Whole padded rows, so that they vectorise; only the lower triangle is read.
    for (int b = 0; b < kDense; ++b) {
      const double wj = weight * j[b];
      for (int k = 0; k < kPhotometricLanes; ++k) s.dense_[b][k] += wj * j[k];
    }
    const double wr = weight * r;
    for (int k = 0; k < kDense; ++k) s.gradient_[k] += wr * j[k];
    for (int p = groups.first[i]; p < groups.first[i + 1]; ++p) {
      const int g = groups.group[p];
      const double wc = weight * groups.component[p];
      for (int k = 0; k < kDense; ++k) s.cross_[g][k] -= wc * j[k];
      for (int q = groups.first[i]; q < groups.first[i + 1]; ++q) s.gains_[g][groups.group[q]] += wc * groups.component[q];
      s.gradient_[kDense + g] -= wc * r;
    }
    s.weighted_ += wr * r;
  }
  sums = s;
}

void PhotometricNormalEquations::add(const PixelLinearisation* pixels, const char* used, std::size_t n,
                                     const PixelGroups& groups, double huber_k) {
  add_pixels(*this, pixels, used, n, groups, huber_k);
}

void PhotometricNormalEquations::assemble(int groups, Eigen::MatrixXd& normal, Eigen::VectorXd& gradient) const {
  const int size = kDense + groups;
  normal.setZero(size, size);
  gradient.resize(size);
  for (int b = 0; b < kDense; ++b)
    for (int a = b; a < kDense; ++a) normal(a, b) = normal(b, a) = dense_[b][a];
  for (int g = 0; g < groups; ++g) {
    for (int a = 0; a < kDense; ++a) normal(a, kDense + g) = normal(kDense + g, a) = cross_[g][a];
    for (int h = 0; h < groups; ++h) normal(kDense + h, kDense + g) = gains_[g][h];
  }
  for (int a = 0; a < size; ++a) gradient(a) = gradient_[a];
}

}  // namespace semtwin::mapping
