// SURF descriptor (Bay et al. 2008, section 4.2): a 20s x 20s square turned to the feature's
// orientation, split into 4 x 4 sub-regions of 5 x 5 Haar responses of size 2s, each sub-region
// summarised by (sum dx, sum dy, sum |dx|, sum |dy|) after Gaussian weighting (sigma 3.3 s), the
// whole vector scaled to unit length.
//
// The responses are taken in the feature's own frame: the square is sampled on a 21 x 21 grid of
// cells of side s (each the mean of an s x s box of pixels), and each Haar response of size 2s is
// the difference of two 2 x 1 cell pairs, centred on the 20 x 20 cell corners. That is the wavelet
// of the paper turned with the feature, rather than an axis-aligned one whose response is rotated
// afterwards, and it costs four look-ups per cell instead of twelve per response.
#pragma once

#include "features/feature.hpp"
#include "image/integral_image.hpp"

namespace semtwin {

// 64 (or 128 if extended) floats for the feature, written to `out`. In the extended form each
// sub-region gives sum dx and sum |dx| split by the sign of dy, then sum dy and sum |dy| split by
// the sign of dx.
void describe(const IntegralImage& integral, const Feature& feature, bool extended, float* out);

// The 21 x 21 cell means, row-major, in grey levels; what describe() builds on (for tests).
void descriptor_cells(const IntegralImage& integral, const Feature& feature, float* cells);

constexpr int kDescriptorCells = 21;

}  // namespace semtwin
