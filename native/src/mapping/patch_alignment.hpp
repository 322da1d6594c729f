// Sub-pixel alignment of a small patch of one image in another (Lucas-Kanade, translation with an
// affine change of brightness): where a point seen at `template_px` in the template appears in
// the target, starting from a guess. The photometric terms let a render be aligned with a frame
// from a camera of different gain, black level and vignetting.
#pragma once

#include <Eigen/Core>

#include "image/gray_image.hpp"

namespace semtwin::mapping {

struct PatchAlignmentOptions {
  int half_size = 5;           // the patch is (2 half_size + 1)^2 pixels
  int max_iterations = 30;
  double tolerance_px = 1e-3;  // stop when the update is smaller
  double max_shift_px = 3.0;   // from the guess; further is a failure (wrong basin)
  double min_correlation = 0.8;
  // The patch must constrain both directions: the smaller eigenvalue of its gradient structure
  // tensor at least this fraction of the larger (an edge alone only fixes the normal direction).
  double min_eigen_ratio = 0.1;
};

struct PatchAlignment {
  bool ok = false;
  Eigen::Vector2d target_px{0, 0};
  double correlation = 0;  // normalised cross-correlation of the aligned patches
  int iterations = 0;
};

PatchAlignment align_patch(const GrayImage& templ, const Eigen::Vector2d& template_px, const GrayImage& target,
                           const Eigen::Vector2d& guess_px, const PatchAlignmentOptions& options = {});

}  // namespace semtwin::mapping
