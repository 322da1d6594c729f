// The photometric step's Gauss-Newton normal equations, summed pixel by pixel. Its parameters are a
// dense block (pose, blur, anisotropy, offset: every pixel's Jacobian has them) and one gain per
// brightness group, whose Jacobian entry is minus the group's component (times the brightness
// model's local slope) and is non-zero only for the few groups active at a pixel. The dense
// block's sums are matrix products over blocks of pixels (their weighted Jacobians side by side),
// the gains' sparse terms a loop over each pixel's active groups: a loop adding every pixel's
// outer product in place cost five times more, the compiler shuffling its 13 x 16 sums through
// memory.
#pragma once

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

namespace semtwin::mapping {

// rotation 3, translation 3, blur, anisotropy, offset, the gain's slope across the frame in x and
// in y, its fall-off from the principal point, the response's exponent
constexpr int kPhotometricDense = 13;
constexpr int kPhotometricLanes = 16;  // a Jacobian row padded to whole vectors of four
constexpr int kPhotometricMaxGroups = 16;  // brightness groups: at most 12 face kinds and the rest

// One pixel's linearisation: the residual (frame - model) and its derivatives in the dense
// parameters, padded with zeros to whole vectors of four.
struct PixelLinearisation {
  double jacobian[kPhotometricLanes];
  double residual;
};

// Pixel i's active groups are group[first[i]] .. group[first[i + 1] - 1], its components (the
// gains' Jacobian is their negative) at the same entries of component.
struct PixelGroups {
  const int* first;
  const std::uint8_t* group;
  const double* component;
};

class PhotometricNormalEquations {
 public:
  // Adds the pixels with used[i], each weighted by Huber's function beyond huber_k (residual
  // units).
  void add(const PixelLinearisation* pixels, const char* used, std::size_t n, const PixelGroups& groups,
           double huber_k);

  // J^T W J and J^T W r over kPhotometricDense + groups parameters.
  void assemble(int groups, Eigen::MatrixXd& normal, Eigen::VectorXd& gradient) const;
  double weighted_squares() const { return weighted_; }

 private:
  static constexpr int kDense = kPhotometricDense, kMaxGroups = kPhotometricMaxGroups;
  Eigen::Matrix<double, kDense, kDense> dense_ = Eigen::Matrix<double, kDense, kDense>::Zero();  // lower triangle
  double cross_[kMaxGroups][kDense] = {};      // [gain][dense parameter]
  double gains_[kMaxGroups][kMaxGroups] = {};  // [column][row]
  double gradient_[kDense + kMaxGroups] = {};
  double weighted_ = 0;
};

}  // namespace semtwin::mapping
