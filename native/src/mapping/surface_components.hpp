// The photometric template's components at the alignment's current blur: for each pixel of a
// MarkerSurface, the groups active there and their values, slopes in blur variance and anisotropy
// parts, interpolated between the two template levels around that blur.
//
// The surface stores every level of every group per pixel (levels x groups floats apart), of which
// an iteration reads two levels of a few groups: a scattered megabyte or more, read from beyond
// the core's own cache. The pair of levels in use is copied out once, contiguous, whenever the
// blur crosses into another pair (rarely: it settles in the first iterations).
#pragma once

#include <cstdint>
#include <vector>

#include "mapping/photometric_alignment.hpp"

namespace semtwin::mapping {

struct Component {
  double value, slope, anisotropy;
};

class SurfaceComponents {
 public:
  // Without `anisotropic` (or a surface without anisotropy), every anisotropy part is 0.
  SurfaceComponents(const MarkerSurface& surface, bool anisotropic);

  // The blur variance (px^2) the components are taken at.
  void set_variance(double variance);

  // Pixel i's entries are first(i) .. first(i + 1) - 1, in increasing group order.
  int first(std::size_t i) const { return first_[i]; }
  int group(int entry) const { return group_[entry]; }
  Component at(int entry) const {
    const Levels& l = levels_[entry];
    return {l.lo + f_ * (l.hi - l.lo), (l.hi - l.lo) / step_, l.alo + f_ * (l.ahi - l.alo)};
  }
  const std::vector<std::uint8_t>& groups() const { return group_; }
  const std::vector<int>& firsts() const { return first_; }

 private:
  struct Levels {
    float lo, hi, alo, ahi;  // the value and anisotropy part at levels k and k + 1
  };
  const MarkerSurface& surface_;
  bool anisotropic_;
  double step_;
  std::vector<int> first_;
  std::vector<std::uint8_t> group_;
  std::vector<Levels> levels_;
  int k_ = -1;     // the lower level copied into levels_
  double f_ = 0;   // the fraction of the way to k + 1
};

}  // namespace semtwin::mapping
