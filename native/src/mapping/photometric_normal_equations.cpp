#include "mapping/photometric_normal_equations.hpp"

#include <cmath>

namespace semtwin::mapping {

void PhotometricNormalEquations::add(const PixelLinearisation* pixels, const char* used, std::size_t n,
                                     const PixelGroups& groups, double huber_k) {
  // A block of pixels' Jacobians, each scaled by the square root of its Huber weight, one pixel a
  // column: the block's J^T W J is then one product.
  constexpr int kBlock = 64;
  Eigen::Matrix<double, kDense, kBlock> block;
  Eigen::Matrix<double, kBlock, 1> root_weighted_residual;
  int filled = 0;
  auto flush = [&] {
    const auto b = block.leftCols(filled);
    dense_.triangularView<Eigen::Lower>() += b * b.transpose();
    Eigen::Map<Eigen::Matrix<double, kDense, 1>>(gradient_) += b * root_weighted_residual.head(filled);
    filled = 0;
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!used[i]) continue;
    const double* j = pixels[i].jacobian;
    const double r = pixels[i].residual, a = std::abs(r);
    const double weight = a <= huber_k ? 1.0 : huber_k / a;
    const double root = std::sqrt(weight);
    block.col(filled) = root * Eigen::Map<const Eigen::Matrix<double, kDense, 1>>(j);
    root_weighted_residual[filled] = root * r;
    if (++filled == kBlock) flush();
    const double wr = weight * r;
    for (int p = groups.first[i]; p < groups.first[i + 1]; ++p) {
      const int g = groups.group[p];
      const double wc = weight * groups.component[p];
      for (int k = 0; k < kDense; ++k) cross_[g][k] -= wc * j[k];
      for (int q = groups.first[i]; q < groups.first[i + 1]; ++q) gains_[g][groups.group[q]] += wc * groups.component[q];
      gradient_[kDense + g] -= wc * r;
    }
    weighted_ += wr * r;
  }
  if (filled) flush();
}

void PhotometricNormalEquations::assemble(int groups, Eigen::MatrixXd& normal, Eigen::VectorXd& gradient) const {
  const int size = kDense + groups;
  normal.setZero(size, size);
  gradient.resize(size);
  normal.topLeftCorner<kDense, kDense>() = dense_.selfadjointView<Eigen::Lower>();
  for (int g = 0; g < groups; ++g) {
    for (int a = 0; a < kDense; ++a) normal(a, kDense + g) = normal(kDense + g, a) = cross_[g][a];
    for (int h = 0; h < groups; ++h) normal(kDense + h, kDense + g) = gains_[g][h];
  }
  for (int a = 0; a < size; ++a) gradient(a) = gradient_[a];
}

}  // namespace semtwin::mapping
